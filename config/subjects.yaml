# Subjects whose right arm exo::controller::GenerateArmUrdf builds (exo-make-arm --subject N;
# exo-sim generates the arm at run time). A new subject is one more entry under `subjects`.
# All values SI: metres and kilograms. See docs/models.md.

# Settings shared by every generated arm.
model:
  # Sternoclavicular joint to glenohumeral centre, as a fraction of stature: half the biacromial
  # width (0.259 H, Drillis and Contini 1966, tabulated in Winter 2009) less about 0.06 m for the
  # SC joint's distance from the midline and the GH centre's from the acromion (assumed):
  # 0.095 H, 0.166 m at 1.75 m.
  clavicle_per_height: 0.095
  # Direction of that segment in the thorax frame (x anterior, y left, z up): lateral, slightly
  # back and up (assumed).
  clavicle_direction: [-0.18, -0.97, 0.16]
  # Links that only separate coincident joint axes (shoulder girdle, shoulder, elbow, wrist)
  # get this small mass and isotropic radius of gyration, so the chain's mass matrix stays well
  # conditioned. Not part of de Leva's segments. Gyration 0.12 m (7.2e-4 kg m^2): near the
  # shoulder's Cardan singularity (abduction 90 deg) the flexion-minus-rotation motion moves
  # only these links, and the motor model's explicit joint damping (1.0 + 0.5 N m s/rad) is
  # stable under 1 ms steps only while D dt / I < 2, i.e. I > 3.75e-4 kg m^2 per link (0.02 m
  # diverged at 77-86 deg, 0.07 m diverged, 0.1 m held; 0.12 m keeps a factor 2). Cost: +1 %
  # on the shoulder's inertia, +45 % on forearm pronation's and +26 % on wrist flexion's (the
  # setting is shared by every virtual link).
  virtual_link: {mass: 0.05, gyration: 0.12}
  # URDF limits of every joint: velocity [rad/s] and the human motor model's torque bound [N m].
  max_velocity: 20.0
  max_torque:
    sc_elevation: 40
    sc_protraction: 40
    shoulder_flexion: 70
    shoulder_abduction: 60
    shoulder_rotation: 40
    elbow_flexion: 70
    forearm_pronation: 10
    wrist_flexion: 12
    wrist_deviation: 10

# The five volunteers of the seed paper (table "Volunteers physical information"): height,
# weight, upper-arm and forearm length as printed there (cm, kg, mm converted to m, kg). The
# segment lengths are taken as joint-centre distances (shoulder to elbow, elbow to wrist).
# Optional per subject: hand (wrist centre to third metacarpal head) [m], clavicle [m],
# strength [-] (a fraction of model.max_torque, in [0.2, 2], default 1: the person's joint torque
# limits). The female volunteers get 0.55: women's upper-body strength is about 52 % of men's
# and their elbow flexors' 50-60 % (Miller et al. 1993, Eur J Appl Physiol 66:254); max_torque
# is an adult man's.
subjects:
  - {id: 1, label: "volunteer #1 (seed paper)", sex: male, height: 1.75, mass: 65, upper_arm: 0.318, forearm: 0.261}
  - {id: 2, label: "volunteer #2 (seed paper)", sex: male, height: 1.77, mass: 75, upper_arm: 0.323, forearm: 0.267}
  - {id: 3, label: "volunteer #3 (seed paper)", sex: female, height: 1.65, mass: 51, upper_arm: 0.293, forearm: 0.255, strength: 0.55}
  - {id: 4, label: "volunteer #4 (seed paper)", sex: female, height: 1.63, mass: 48, upper_arm: 0.290, forearm: 0.251, strength: 0.55}
  - {id: 5, label: "volunteer #5 (seed paper)", sex: male, height: 1.80, mass: 80, upper_arm: 0.332, forearm: 0.273}
