# humo's blend stages (map, criteria, blend): every threshold and weight, with its meaning,
# unit and default.  `humo map|criteria|blend --config FILE` reads another file of this shape;
# a key left out keeps the default written here (humo/blend/settings.py holds the same values).
mapping:
  nodes: 40              # path nodes per phase (the paper's |M|)
  search_fps: 30.0       # [Hz] clip frames are searched at about this rate (CMU is 120 Hz)
  match_threshold: 0.35  # [m] RMS point distance (invariant metric) of a matching frame
  min_matches: 3         # matching frames that make a clip a candidate
  ends_per_clip: 3       # start and end frames tried per candidate clip (the best local minima)
  max_segments: 12       # at most this many warps fitted per phase (best-first by a lower bound on the energy)
  min_seconds: 0.5       # [s] shortest segment
  max_seconds: 15.0      # [s] longest segment
  slope: [0.8, 1.2]      # the warp's step bounds, times the mean step (the paper's L_l, L_u)
  travel_ratio: 1.5      # a walk's segment travels within this factor of the path ...
  travel_slack: 0.3      # [m] ... give or take this much
  walk_travel: 0.5       # [m] a walk phase shorter than this is held to the act's rule
  act_travel: 1.0        # [m] an act's segment travels at most this much more than the path
  effort_ratio: 1.5      # an act's segment moves the body within this factor of the path ...
  effort_slack: 0.05     # [m] ... give or take this much
  heading_walks: false   # a walk's segment should change the root's heading like the path (the
                         # invariant metric cannot see a turn); a preference, relaxed with a warning
                         # when no segment turns so.  Off: not better on the benchmark scenes
                         # (humo/blend/mapping.py says why)
  heading_acts: false    # ... and an act's segment too
  heading_tolerance: 0.79  # [rad] ... give or take this much (45 deg)
  runners_up: 4          # segments kept beside the winner in the MAP artifact
criteria:
  clr:
    samples: 256         # samples per frame and component (Sobol: a power of two)
    reach: 0.1           # [m] body travel of one DOF's half-range around the posture
    sobol: true          # scrambled Sobol points (true) or independent uniform samples
    spacing: 0.03        # [m] body travel between frames where CLR is evaluated (interpolated)
    max_frames: 64       # at most this many CLR frames per motion
  ps:
    sigma2: 0.2          # [rad] PS = exp(-d / sigma2) * omega, d the RMS per-DOF distance
    eps: 0.3             # [rad] parent condition of the conditional distance
    eps1: 0.4            # [rad] "similar in the component" for omega
    eps2: 0.3            # [rad] "similar in the parent" for omega
  tv:
    floor: 1.0           # [N m] floor of TV's denominator |lerp(tau_s, tau_g)|
blend:
  t1: 0.5                # CLR above which a component is in open space (the paper's 50 %)
  t2: 0.3                # PS below which a posture looks unnatural
  t3: 3.0                # TV above which a posture's torques look unnatural
  sigma2: 0.02           # [rad^2] perturbation weight mu = exp(-d^2 / sigma2) (open space)
  lambda: 0.5            # weight of the smoothness term of inference
  eps: 0.3               # [rad] parent condition of inference and perturbation
  smoothing: 0.05        # [s] standard deviation of the temporal filter on blended components
