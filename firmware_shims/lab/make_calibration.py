# Writes the tars-lab cameras' ground-truth calibration (left/right.yaml,
# left/right_pose.yaml). Run from this folder: python3 make_calibration.py
import math
def sub(a,b): return [a[i]-b[i] for i in range(3)]
def norm(a):
    n=math.sqrt(sum(x*x for x in a)); return [x/n for x in a]
def cross(a,b): return [a[1]*b[2]-a[2]*b[1], a[2]*b[0]-a[0]*b[2], a[0]*b[1]-a[1]*b[0]]
def dot(a,b): return sum(a[i]*b[i] for i in range(3))
target=[0.25,0.0,0.72]
centre=[2.0,-0.8,1.15]   # midpoint between the two cameras, robot base frame
up=[0,0,1]
z=norm(sub(target,centre))          # camera forward
x=norm(cross(z,up))                 # camera right  (z x up) -> right-handed with y down
y=cross(z,x)                        # camera down
base=0.12
for eye,off in (("left",-base/2),("right",base/2)):
    c=[centre[i]+off*x[i] for i in range(3)]
    R=[x,y,z]   # rows: camera axes in base frame => R_camera_base
    t=[-dot(R[i],c) for i in range(3)]
    T=[R[0]+[t[0]],R[1]+[t[1]],R[2]+[t[2]],[0,0,0,1]]
    with open(f"{eye}_pose.yaml","w") as f:
        f.write(f"# tars-lab {eye} camera: the robot base frame in this camera's frame\n")
        f.write(f"# (OpenCV camera axes: x right, y down, z forward; metres).\n")
        f.write(f"# Camera centre in the base frame: [{c[0]:.4f}, {c[1]:.4f}, {c[2]:.4f}],\n")
        f.write(f"# looking at [{target[0]}, {target[1]}, {target[2]}]; stereo baseline {base} m.\n")
        f.write("T_camera_base:\n  rows: 4\n  cols: 4\n  data: [")
        f.write(", ".join(f"{v:.9f}" if abs(v)>1e-12 else "0.0" for row in T for v in row))
        f.write("]\n")
    fx=fy=620.0; cx=319.5+( -1.5 if eye=="left" else 2.0); cy=239.5+0.8
    k=[-0.12,0.05,0.0008,-0.0005,0.0] if eye=="left" else [-0.11,0.045,-0.0006,0.0004,0.0]
    with open(f"{eye}.yaml","w") as f:
        f.write(f"""# tars-lab {eye} camera intrinsics (ROS camera_info). These are the ground
# truth of the emulated cameras; a real lab writes its own from a calibration.
image_width: 640
image_height: 480
camera_name: tars_lab_{eye}
camera_matrix:
  rows: 3
  cols: 3
  data: [{fx}, 0.0, {cx}, 0.0, {fy}, {cy}, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [{", ".join(str(v) for v in k)}]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [{fx}, 0.0, {cx}, 0.0, 0.0, {fy}, {cy}, 0.0, 0.0, 0.0, 1.0, 0.0]
""")
