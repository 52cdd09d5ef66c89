"""Throwaway driver of the s2 controller on the KUKA pair (work in progress, see docs/s2_wip.md).

Run from the repository root with PYTHONPATH=src: python scripts/s2_prototype.py z x y [N]
(phases z, x, y, rz, rx in order; N: print every N-th tick)."""
import numpy as np, mujoco, time, sys
from inhand.models.objects import ObjectSpec
from inhand.models.arms.kuka_pair_scene import build_kuka_pair_scene, CAMERA_NAME, TAG_SITE, OBJECT_GEOM
from inhand.models.arms import kuka_pair as kp
from inhand.sensors.tactile_array import TactileArrayConfig, TactileArraySensor
from inhand.sensors.fiducial_camera import NoisyPoseConfig, NoisyPoseSensor, PoseNoiseProfile, camera_pose_W
from inhand.sensors.joint_encoder import JointEncoder, JointEncoderConfig
from inhand.sim.plant import SimPlant, SimPlantConfig
from inhand.control.visuotactile import VisuotactileController
from inhand.control.visuotactile_config import VisuotactileConfig, VisionGraspTask, MoveObjectTask
from inhand.loop.phase import run_phase
from inhand.loop.safety import SafetyFilter
from inhand.spatial.transforms import make
from inhand.spatial.rotations import axis_angle_to_matrix, so3_log

class DlsIk:
    def __init__(self, model, sites):
        self.m=model; self.d=mujoco.MjData(model); self.ids=[model.site(s).id for s in sites]
    def velocities(self, q, targets, dt):
        m,d=self.m,self.d; d.qpos[:]=q; mujoco.mj_kinematics(m,d); mujoco.mj_comPos(m,d)
        J=np.zeros((12,m.nv)); e=np.zeros(12)
        for k,(sid,X) in enumerate(zip(self.ids,targets)):
            jp=np.zeros((3,m.nv)); jr=np.zeros((3,m.nv)); mujoco.mj_jacSite(m,d,jp,jr,sid)
            J[6*k:6*k+3]=jp; J[6*k+3:6*k+6]=jr
            e[6*k:6*k+3]=X[:3,3]-d.site_xpos[sid]
            e[6*k+3:6*k+6]=so3_log(X[:3,:3]@d.site_xmat[sid].reshape(3,3).T)
        lam=1e-4
        return J.T@np.linalg.solve(J@J.T+lam*np.eye(12), e)/dt

obj = ObjectSpec(name="box", shape="box", size=(0.08,0.03,0.03), mass=0.2, friction=1.0)
import os, json
from inhand.models.scene import PhysicsOptions
phys = PhysicsOptions(timestep=0.002, impratio=float(os.environ.get("IMP","10")), noslip_iterations=int(os.environ.get("NOSLIP","5")))
from inhand.models.arms.kuka_pair_scene import KukaPairScene
from inhand.models.arms.kuka_pair import PadFoam
foam = None if os.environ.get("FOAM")=="none" else PadFoam(**json.loads(os.environ.get("FOAM","{}")))
spec, tag = build_kuka_pair_scene(obj, physics=phys, scene=KukaPairScene(foam=foam))
import os, json
if os.environ.get("PADSOL"):
    sr, si = json.loads(os.environ["PADSOL"])
    for p_ in kp.PAD_NAMES:
        g_=spec.geom(f"{p_}_pad"); g_.solref=sr; g_.solimp=list(si)+[0.5,2.0]
if os.environ.get("MARGIN"):
    for p_ in kp.PAD_NAMES:
        g_=spec.geom(f"{p_}_pad"); g_.margin=float(os.environ["MARGIN"])
if os.environ.get("TORS"):
    g_=spec.geom("object_geom"); fr=list(g_.friction); fr[1]=float(os.environ["TORS"]); g_.friction=fr
m = spec.compile()
robot = kp.build_kuka_pair().compile()
enc = JointEncoder(JointEncoderConfig(joint_names=kp.JOINT_NAMES, rate_hz=500, resolution_rad=1e-6), m)
pads=[TactileArraySensor(TactileArrayConfig(name=p, rate_hz=30.0), m) for p in kp.PAD_NAMES]
std = (0.00052, 0.00008, 0.00052, np.radians(0.017), np.radians(0.013), np.radians(0.004))
cam = NoisyPoseSensor(NoisyPoseConfig(name="marker", camera=CAMERA_NAME, tag_id=0, tag_size_m=0.04, tag_site=TAG_SITE, noise=PoseNoiseProfile(std=std)), m)
rng=np.random.default_rng(0)
plant = SimPlant(m, config=SimPlantConfig(actuators=kp.ACTUATOR_NAMES, palm_body=kp.ROBOT_BASE_BODY, object_body="object", object_geom=OBJECT_GEOM, finger_geoms=dict(zip(kp.ARM_NAMES, [f"{p}_pad" for p in kp.PAD_NAMES]))), joint_sensor=enc, sensors=[*pads, cam], rng=rng)
plant.set_joint_positions(np.array(kp.OPEN_POSE))
X_BC = camera_pose_W(m, plant.data, CAMERA_NAME)
chains = kp.arm_chains()
cfg = VisuotactileConfig(**json.loads(os.environ.get("CFG","{}")))
import os
from inhand.kinematics.pose_diff_ik import PoseDiffIk, PoseDiffIkConfig
ik = DlsIk(robot, kp.TIP_SITES) if os.environ.get("DLS") else PoseDiffIk(robot, kp.TIP_SITES, nominal_q=np.array(kp.OPEN_POSE), config=PoseDiffIkConfig())
ctl = VisuotactileController(cfg, chains, ik, X_BC=X_BC, pad_sensors=kp.PAD_NAMES, camera_sensor="marker", lower=np.array(kp.DESCRIPTION.lower), upper=np.array(kp.DESCRIPTION.upper))
from inhand.loop.safety import SafetyFilter
import inspect; print(inspect.signature(SafetyFilter))
from inhand.loop.safety import SafetyConfig
safety = SafetyFilter(SafetyConfig(q_lower=np.array(kp.DESCRIPTION.lower), q_upper=np.array(kp.DESCRIPTION.upper), max_step_rad=0.05, stale_after_s=0.1), np.array(kp.OPEN_POSE))
oid = m.body("object").id; tid = m.site(TAG_SITE).id
log=[]
def on_tick(r):
    d=plant.data
    X = make(d.site_xmat[tid].reshape(3,3), d.site_xpos[tid])
    tel=r.status.telemetry
    est = ctl._pose.estimate(d.time, [c.fk(r.observation.joints.q[list(c.joint_indices)]) for c in chains])
    log.append((d.time, X, r.status.code.value, r.status.reason, tel.get("force_n"), tel.get("position_error_m"), tel.get("rotation_error_rad"), 1000*(est.X_BO[:3,3]-X[:3,3])))
t0=time.time()
ctl.reset(plant.read(), VisionGraspTask())
res = run_phase(plant, ctl, safety, control_dt=0.008, duration_s=8.0, on_tick=on_tick, until=lambda s: s.code.value=="holding")
print("grasp", res.status.code, res.status.reason, res.ticks, res.failure, "wall", time.time()-t0)
for row in log[::60]: print(f"{row[0]:.2f} {row[1][:3,3]} {row[2]} {row[3]} {row[4]}")
X0 = log[-1][1].copy()
def move(dp, R=np.eye(3), dur=6.0):
    global log
    est = ctl._pose.estimate(plant.time, [c.fk(plant.read().joints.q[list(c.joint_indices)]) for c in chains])
    goal = est.X_BO.copy(); goal[:3,3]+=dp; goal[:3,:3]=R@goal[:3,:3]
    ctl.reset(plant.read(), MoveObjectTask(X_BO_goal=goal))
    log=[]
    r = run_phase(plant, ctl, safety, control_dt=0.008, duration_s=dur, on_tick=on_tick)
    print("move", dp, r.status.code, r.status.reason, r.failure)
    for row in log[::int(sys.argv[-1]) if sys.argv[-1].isdigit() else 50]:
        X=row[1]; print(f"{row[0]:.2f} err {1000*np.linalg.norm(X[:3,3]-goal[:3,3]):.2f}mm rot {np.degrees(np.linalg.norm(so3_log(goal[:3,:3]@X[:3,:3].T))):.2f} f {row[4]} {row[2]} esterr {row[7]} cerr {row[5]}")
for a in sys.argv[1:]:
    if a=="z": move([0,0,0.1])
    if a=="x": move([0.1,0,0])
    if a=="y": move([0,0.1,0])
    if a=="rz": move([0,0,0], axis_angle_to_matrix([0,0,1], np.radians(30)))
    if a=="rx": move([0,0,0], axis_angle_to_matrix([1,0,0], np.radians(25)))
print("wall", time.time()-t0)
q=plant.read().joints.q
lo=np.array(kp.DESCRIPTION.lower); hi=np.array(kp.DESCRIPTION.upper)
print("q", np.round(q,3)); print("margin lo", np.round(q-lo,3)); print("margin hi", np.round(hi-q,3))
for c in chains: print(c.name, np.round(c.fk(q[list(c.joint_indices)])[:3,3],3))
