# Hammer node, modal-test scenario (paper §3.1.1, Fig. 7c): roving hammer over a 3 x 8 web grid.
#   python -m gear_rig.nodes.hammer --ros-args --params-file config/hammer.yaml
/**/hammer:
  ros__parameters:
    use_sim_time: true             # /clock from the simulator
    points: [""]            # [""]: the web grid below (rig/info's preset); else point names
    body: pinion
    rings: 3
    angles: 8
    hits: 3                 # per point
    interval: 0.75          # s between hits (> frf record_length + pretrigger)
    contact_time: 1.0e-4    # s: half sine flat to ~10 kHz (steel tip)
    peak_force: 100.0       # N
    direction: [1.0, 0.0, 0.0]   # out of the web's plane (u_x), stationary frame
    double_every: 0         # every n-th hit a deliberate double hit (0: none)
    double_delay: 1.0e-3    # s
    double_ratio: 0.5
    start_delay: 0.5        # s after rig/info (simulation time with use_sim_time)
    lead: 0.5               # s of simulation time a pulse is published early
    settle: 1.0             # s of wall time after peers matched before the plan starts
    subscribers: 3          # wait for simulator, frf and recorder on hammer/impact
    progress_subscribers: 2 # and for frf and recorder on hammer/progress
