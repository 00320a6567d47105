# FRF node, modal-test scenario (paper §3.1.1, Table 1).
#   python -m gear_rig.nodes.frf --ros-args --params-file config/frf.yaml
/**/frf:
  ros__parameters:
    use_sim_time: true             # /clock from the simulator
    trigger_level: 10.0            # N, upward crossing of hammer_force
    pretrigger: 0.005              # s
    record_length: 0.5             # s per hit (2 Hz resolution)
    force_window: 2.0e-3           # s after the trigger
    exponential_window_end: 0.01   # final value of the exponential window (1: none)
    force_full_scale: 2000.0       # N (overload at 99 %)
    response_full_scale: 4900.0    # m/s^2 (500 g)
    double_hit_fraction: 0.1
    fmin: 20.0                     # Hz
    fmax: 1000.0                   # Hz
    tolerance: 0.01                # frequency match (relative)
    excitation_threshold: 0.01     # excited: modal accelerance >= 1 % of the band's largest
    pol_order: 30
    channels: [""]                 # [""]: acc.<sensor>.<axis> of every rig/info sensor
    damping_alpha: -1.0            # < 0: the preset's / default (set to the simulator's)
    damping_beta: -1.0
    finish_grace: 1.0              # s to wait for a late last record after "done"
    output_dir: ""                 # "" = no files; else modal_test.uff / .json / .csv
