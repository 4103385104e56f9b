# Unimation Puma 560 (6 revolute joints), standard DH, with the pedestal, as in the Robotics
# Toolbox for Python's model (roboticstoolbox-python 1.5.0, models/DH/Puma560.py, P. Corke).
#
# Sources (SI units):
# - DH table: P. Corke, "A simple and systematic approach to assigning Denavit-Hartenberg
#   parameters", IEEE Trans. Robotics 23(3), 2007 (the Puma 560 example), and the Toolbox's
#   Puma560, which adds the pedestal: d1 = 26.45 in from the mounting surface to the shoulder
#   axis. The table goes back to Armstrong, Khatib & Burdick, "The explicit dynamic model and
#   inertial parameters of the PUMA 560 arm", ICRA 1986, after Paul's choice of link twists
#   (the zero angle is "righty").
# - Masses, centres of mass (in DH frame i) and inertias about the centre of mass:
#   P. Corke and B. Armstrong-Hélouvry, "A search for consensus among model parameters
#   reported for the PUMA 560 robot", ICRA 1994, as tabulated in the Toolbox's Puma560.
#   m1 = 0: Armstrong found no value for it, and it does not enter the gravity torques.
# - Joint ranges: Wang & Chen, "A combined optimization method for solving the inverse
#   kinematics problem", IEEE Trans. RA 7(4), 1991 (the Toolbox's qlim).
# - Damping: the Toolbox's motor viscous friction B referred to the joint, B·G², with its gear
#   ratios G (Corke & Armstrong-Hélouvry 1994).
# - Effort and velocity limits: STAND-INS, not from a source we could check here: round values
#   above the gravity torques over the joint ranges (joint 2 needs about 90 N·m).
# - Collision capsules (`collision:`): OUR ESTIMATES along the DH link lines, not from a
#   published collision model: the pedestal a column of radius 0.1 m up to 0.2 m below the
#   shoulder axis; the trunk a 0.13 m ball about the shoulder; the upper arm (a2 = 0.4318 m)
#   a capsule of radius 0.08 m between the shoulder and elbow axes; the forearm (d4 = 0.4318 m)
#   one of radius 0.05 m from the elbow to the wrist centre; the flange a 0.04 m ball 0.06 m
#   beyond the wrist centre. The radii are about half the link sections of the arm's usual
#   outline drawings; the forearm and flange meet at the wrist (left out: `ignore`).
# The tool point is the origin of DH frame 6, which is the wrist centre (d6 = 0): joints 4-6
# do not move it, so the position Jacobian has three zero columns.
name: puma560
description: Unimation Puma 560, 6R, standard DH (Corke 2007; Armstrong et al. 1986; Corke & Armstrong-Hélouvry 1994)
params:
  d1: 0.67183    # [m] 26.45 in, mounting surface to shoulder axis (the pedestal)
  a2: 0.4318     # [m] upper arm
  a3: 0.0203     # [m] elbow offset
  d3: 0.15005    # [m] shoulder offset
  d4: 0.4318     # [m] forearm, elbow to wrist centre
  g: 9.81        # [m/s²]
  m2: 17.4       # [kg]
  m3: 4.8        # [kg]
  m4: 0.82       # [kg]
  m5: 0.34       # [kg]
  m6: 0.09       # [kg]
base: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
joints:
  - {name: q1, type: revolute, theta: 0, d: d1, a: 0, alpha: pi/2,
     limits: {lower: -160*pi/180, upper: 160*pi/180, velocity: 2.0, effort: 100.0},
     damping: 1.48e-3 * 62.6111**2}
  - {name: q2, type: revolute, theta: 0, d: 0, a: a2, alpha: 0,
     limits: {lower: -45*pi/180, upper: 225*pi/180, velocity: 2.0, effort: 200.0},
     damping: 0.817e-3 * 107.815**2}
  - {name: q3, type: revolute, theta: 0, d: d3, a: a3, alpha: -pi/2,
     limits: {lower: -225*pi/180, upper: 45*pi/180, velocity: 2.0, effort: 100.0},
     damping: 1.38e-3 * 53.7063**2}
  - {name: q4, type: revolute, theta: 0, d: d4, a: 0, alpha: pi/2,
     limits: {lower: -110*pi/180, upper: 170*pi/180, velocity: 4.0, effort: 25.0},
     damping: 71.2e-6 * 76.0364**2}
  - {name: q5, type: revolute, theta: 0, d: 0, a: 0, alpha: -pi/2,
     limits: {lower: -100*pi/180, upper: 100*pi/180, velocity: 4.0, effort: 20.0},
     damping: 82.6e-6 * 71.923**2}
  - {name: q6, type: revolute, theta: 0, d: 0, a: 0, alpha: 0,
     limits: {lower: -266*pi/180, upper: 266*pi/180, velocity: 4.0, effort: 20.0},
     damping: 36.7e-6 * 76.686**2}
bodies:   # centre of mass in DH frame i [m]; principal inertias about it [kg·m²]
  - {mass: 0, com: [0, 0, 0], inertia: [0, 0.35, 0]}
  - {mass: m2, com: [-0.3638, 0.006, 0.2275], inertia: [0.13, 0.524, 0.539]}
  - {mass: m3, com: [-0.0203, -0.0141, 0.070], inertia: [0.066, 0.086, 0.0125]}
  - {mass: m4, com: [0, 0.019, 0], inertia: [1.8e-3, 1.3e-3, 1.8e-3]}
  - {mass: m5, com: [0, 0, 0], inertia: [0.3e-3, 0.4e-3, 0.3e-3]}
  - {mass: m6, com: [0, 0, 0.032], inertia: [0.15e-3, 0.15e-3, 0.04e-3]}
collision:
  source: our estimates (see the header); segments along the DH link lines
  shapes:
    - {link: frame0, capsule: {from: [0, 0, 0], to: [0, 0, d1 - 0.2], radius: 0.1}}
    - {link: frame1, sphere: {centre: [0, 0, 0], radius: 0.13}}
    - {link: frame2, capsule: {from: [-a2, 0, 0], to: [0, 0, 0], radius: 0.08}}
    - {link: frame3, capsule: {from: [0, 0, 0], to: [0, 0, d4], radius: 0.05}}
    - {link: frame6, sphere: {centre: [0, 0, 0.06], radius: 0.04}}
  ignore: [[frame3, frame6]]
