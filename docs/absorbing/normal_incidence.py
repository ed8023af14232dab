"""Normal-incidence reflection of a plane P or S wave off an absorbing layer (docs/absorbing.md).

The slab of `unit::transmitting` (a uniform traction over the free top face z = 0, free
lateral faces, the receiver on the axis at depth L = cP), its bottom at 3L either
transmitting or absorbing with layers of 5, 10 and 20 spacings (R = 0.1 and 0.01), against
the same slab deep enough that its own bottom does not answer within the window:
R = max |v - v_deep| over t >= 4.5 in units of T/(rho c).

    python3 docs/absorbing/normal_incidence.py P 8 [triangle|ricker]

Runs target/release/spm (or $SPM); needs numpy; writes its runs under $TMPDIR/spm-normal.
"""
import subprocess, numpy as np, math, sys, os, tempfile
SPM = os.environ.get("SPM", os.path.join(os.path.dirname(__file__), "..", "..", "target", "release", "spm"))
TIME = sys.argv[3] if len(sys.argv) > 3 else "triangle"
TIMES = {"triangle": '{type="triangle",peak_time=1.0}', "ricker": '{type="ricker",frequency=0.5,delay=2.0}'}
OUT = os.path.join(tempfile.gettempdir(), "spm-normal")
def run(name, wave, ppw, depth_L, bottom, width, refl, half, tend, dt):
    c = math.sqrt(3) if wave=="P" else 1.0
    L=c; dx=2*L/ppw
    nx=2*int(round(half/dx))+1; ny=5; nz=int(round(depth_L*L/dx))+1
    wx=(nx-1)*dx; wy=(ny-1)*dx; d=(nz-1)*dx
    tr="[0,0,1]" if wave=="P" else "[1,0,0]"
    o=[f"domain.max=[{wx},{wy},{d}]", f"lattice.n=[{nx},{ny},{nz}]",
       'boundary.x_min="free"','boundary.x_max="free"','boundary.y_min="free"','boundary.y_max="free"','boundary.z_min="free"',
       f'boundary.z_max="{bottom}"',
       f'loads=[{{type="traction",face="z_min",min=[0,0,0],max=[{wx},{wy},0],traction={tr},time={TIMES[TIME]}}}]',
       f'receivers=[{{name="axis",position=[{wx/2},{wy/2},{L}]}}]',
       'reference.kind="none"','output.plots=false',f'time.duration={tend}',f'time.dt={dt}']
    if wave=="P": o+=["material.lambda=0","material.mu=1.5"]
    if bottom=="absorbing": o+=[f"absorbing.width={width}",f"absorbing.reflection={refl}"]
    args=[SPM,"run","--no-store","--overwrite","--out",os.path.join(OUT, name)]
    for x in o: args+=["--set",x]
    r=subprocess.run(args,capture_output=True,text=True)
    if r.returncode: print(r.stderr[-1500:]); sys.exit(1)
    a=np.genfromtxt(os.path.join(OUT, name, "receivers", "axis.csv"),delimiter=",",names=True)
    col="vz" if wave=="P" else "vx"
    return a["t"], a[col]*c
os.makedirs(OUT, exist_ok=True)
wave=sys.argv[1]; ppw=int(sys.argv[2])
c = math.sqrt(3) if wave=="P" else 1.0
dx=2*c/ppw; dt=0.2*dx/math.sqrt(3)
Ws=[5,10,20]; tend=8+max(Ws)*2*dx/c+1
half=c*tend+5
td,vd=run(f"{wave}{ppw}_deep",wave,ppw,tend/2+3,"transmitting",0,0,half,tend,dt)
for (b,w,r) in [("transmitting",0,0)]+[("absorbing",w,R) for w in Ws for R in (0.1,0.01)]:
    t,v=run(f"{wave}{ppw}_{b}_{w}_{r}",wave,ppw,3,b,w,r,half,tend,dt)
    n=min(len(t),len(td)); m=(t[:n]>=4.5)
    print(wave,ppw,TIME,b,w,r,"R=%.5f"%np.abs(v[:n]-vd[:n])[m].max(),flush=True)
