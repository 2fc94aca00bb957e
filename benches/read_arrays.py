#!/usr/bin/env python3
"""Read a run's tables the way a NumPy / ParaView user would (docs/results-format.md, "Arrays"):
numpy.load of every .npy file named in result.json's `arrays` block, compared with the inline
lists when result.json has them, and, when the `vtk` module is installed, field.vti through VTK's
own vtkXMLImageDataReader, compared with field.npy point by point.

    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install numpy vtk
    cargo build --release
    /tmp/venv/bin/python benches/read_arrays.py out/poured_wedge [more output directories]

Prints one line per table and exits 1 on the first disagreement."""
import json
import os
import sys

import numpy


def tables(block, path=""):
    """(document path, table entry) for every table of the `arrays` block."""
    for k, v in block.items():
        p = f"{path}.{k}" if path else k
        if isinstance(v, dict) and "npy" in v:
            yield p, v
        elif isinstance(v, dict):
            yield from tables(v, p)
        elif isinstance(v, list):
            for i, e in enumerate(v):
                if isinstance(e, dict) and "npy" in e:
                    yield f"{p}[{i}]", e


def inline(doc, path):
    """The document object a table path names (`profiles[1]`, `theory.base_profile`)."""
    o = doc
    for part in path.split("."):
        if part.endswith("]"):
            name, i = part[:-1].split("[")
            o = o.get(name, [])[int(i)]
        else:
            o = o.get(part, {})
    return o


def check(d):
    r = json.load(open(os.path.join(d, "result.json")))
    a = r["arrays"]
    for path, t in tables(a):
        arr = numpy.load(os.path.join(d, t["npy"]))
        assert arr.dtype == numpy.dtype("<f8") and arr.flags["C_CONTIGUOUS"], t["npy"]
        assert list(arr.shape) == t["shape"], (t["npy"], arr.shape, t["shape"])
        obj = inline(r, path)
        compared = 0
        for j, c in enumerate(t["columns"]):
            lst = obj.get(c) if a["inline"] and isinstance(obj, dict) else None
            if isinstance(lst, list) and len(lst) == arr.shape[0]:
                ref = numpy.array([numpy.nan if v is None else v for v in lst], dtype=float)
                ok = numpy.allclose(arr[:, j], ref, rtol=4e-16, atol=0, equal_nan=True)
                assert ok, (t["npy"], c)
                compared += 1
        print(f"{d}: {path}: {t['npy']} {arr.shape}, {compared} columns equal to the inline lists")
    f = a.get("field")
    if f and f.get("vti"):
        try:
            import vtk
            from vtk.util.numpy_support import vtk_to_numpy
        except ImportError:
            print(f"{d}: field.vti not checked (no vtk module)")
            return
        rd = vtk.vtkXMLImageDataReader()
        rd.SetFileName(os.path.join(d, f["vti"]))
        rd.Update()
        img = rd.GetOutput()
        nx, ny, _ = img.GetDimensions()
        ox, oy, _ = img.GetOrigin()
        sx, sy, _ = img.GetSpacing()
        bins = numpy.load(os.path.join(d, f["npy"]))
        cols = f["columns"]
        x, z = bins[:, cols.index("x")], bins[:, cols.index("z")]
        i = numpy.rint((x - ox) / sx).astype(int)
        m = numpy.rint((-z - oy) / sy).astype(int)
        assert (i >= 0).all() and (i < nx).all() and (m >= 0).all() and (m < ny).all()
        pid = i + nx * m
        for name in ["sigma_zz", "sigma_xx", "sigma_xz", "fill", "mobilised_deg"]:
            v = vtk_to_numpy(img.GetPointData().GetArray(name))
            assert v.shape == (nx * ny,), name
            same = numpy.array_equal(v[pid], bins[:, cols.index(name)], equal_nan=True)
            assert same, name
            rest = numpy.ones(nx * ny, bool)
            rest[pid] = False
            assert numpy.isnan(v[rest]).all(), name
        print(f"{d}: field.vti read by VTK {vtk.vtkVersion.GetVTKVersion()}: {nx} x {ny} points, "
              f"origin ({ox}, {oy}), spacing ({sx}, {sy}); every array equals field.npy")


if __name__ == "__main__":
    for d in sys.argv[1:]:
        check(d)
