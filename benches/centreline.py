#!/usr/bin/env python3
"""The centreline of a poured wedge, measured (docs/continuum.md, "Known deviations"): for each
depth H, the relative deviation from the continuum of the two base sites nearest x = 0 (the notch),
the largest and smallest relative deviation in the fan 2 spacings <= |x| < tan(theta_R) H (the
ripple), and the site-wise and binned L1 errors. Run from the repository root after
`cargo build --release`: python3 benches/centreline.py"""
import json,math,os,struct,subprocess,sys,tempfile
def npy_columns(path, columns):
    """A table of result.json's `arrays` block (a .npy file: 2-D <f8, C order) as {column: list}."""
    b=open(path,'rb').read()
    n=struct.unpack('<H',b[8:10])[0]; h=b[10:10+n].decode()
    rows,cols=(int(v) for v in h[h.index("'shape': (")+10:].split(')')[0].split(',')[:2])
    v=struct.unpack(f'<{rows*cols}d',b[10+n:10+n+8*rows*cols])
    return {c:list(v[j::cols]) for j,c in enumerate(columns)}
def table(d,out,key):
    """The arrays of the table `key` (`base`, `theory.base_profile`): inline lists or the .npy file."""
    t=d['arrays']
    for k in key.split('.'): t=t[k]
    return npy_columns(os.path.join(out,t['npy']),t['columns'])
B=os.path.join('target','release','forcelattice')
TMP=tempfile.mkdtemp(prefix='centreline-')
def run(scen, H, sets, tag):
    out=os.path.join(TMP,f'{tag}-{H}')
    cmd=[B,'run',scen,'--set',f'lattice.layers={H}','--set','output.profiles=[]','--set','output.field=null','--out',out,'--overwrite','--no-plots'] 
    for s in sets: cmd+=['--set',s]
    r=subprocess.run(cmd,capture_output=True,text=True)
    if r.returncode: 
        cmd.remove('--no-plots'); r=subprocess.run(cmd,capture_output=True,text=True)
    d=json.load(open(out+'/result.json'))
    base=table(d,out,'base'); x=base['x']; l=base['sigma_zz']
    p=table(d,out,'theory.base_profile')['sigma_zz']
    s=d['lattice']['column_spacing']
    lp=None
    osl=d['theory']['osl']
    return x,l,p,s,d
def stats(scen,sets,tag,Hs):
    for H in Hs:
        x,l,p,s,d=run(scen,H,sets,tag)
        i0=min(range(len(x)),key=lambda i:abs(x[i]))
        # nearest sites to x=0 (both sides)
        near=sorted(range(len(x)),key=lambda i:abs(x[i]))[:2]
        notch=[(round(x[i],3), round(100*(l[i]-p[i])/p[i],1)) for i in near]
        # fan: |x| < lambda+ H , excluding |x|<2 s
        lam=None
        th=d['resolved']['rule'] if 'resolved' in d else d['scenario']['rule']
        tr=math.tan(math.radians(th['theta_right_deg']))
        fan=[(l[i]-p[i])/p[i] for i in range(len(x)) if 2*s<=abs(x[i])<tr*H]
        c=d['comparison']['base']['sigma_zz']
        print(f"{tag} H={H}: notch {notch}; fan ripple max {100*max(fan):+.1f}% min {100*min(fan):+.1f}%  L1 {100*c['l1_rel']:.3f}% binned {100*c['l1_rel_binned']:.3f}%")
if __name__=='__main__':
    Hs=[100,200,400,800,1600]
    stats('scenarios/poured_wedge.json',[], 'pw',Hs)
    stats('scenarios/fpa_wedge.json',[], 'fpa15',Hs)
    for phi in [25,30,35,40]:
        stats('scenarios/fpa_repose_30.json',[f'rule.repose_deg={phi}'], f'fpa{phi}',Hs)
