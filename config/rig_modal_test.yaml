# Rig parameters, scenario "modal-test" (§3.1.1: the thin-web piece, clamped ends, at rest):
#   python -m gear_rig.nodes.simulator --ros-args --params-file config/rig_modal_test.yaml
#   gear-rig rig --scenario modal-test  (simulator, recorder; hammer and frf read hammer.yaml /
#   frf.yaml first, then their sections here)
/**/simulator:
  ros__parameters:
    scenario: modal-test
    model: elastic
    real_time_factor: 1.0
    sample_rate: 51200.0
    block_size: 512
    speed: 0.0
    torque: 0.0
    imu_decimation: 5120         # accel/<sensor> at 10 Hz (display only: the DAQ blocks carry
                                 # the accelerometers at 51.2 kHz); 1 kHz overloaded the recorder
    seed: 0
    cutoff_hz: 5000.0            # the band is 20..1000 Hz: 5x its top (25 kHz: 165 s end to end)
    damping_alpha: 3.660107945929856      # Rayleigh 1 % at 30 Hz and 1 kHz:
    damping_beta: 3.0903872445028225e-06  # gear_rig.core.dynamics.rayleigh(0.01, 30, 1000)
    sensors: [web, shaft]
    sensor:
      web:
        point: "pinion.web@0.15,30"
        axes: xyz
        sensitivity: 0.0
        noise_density: 2.0e-4
        bandwidth_hz: 0.0        # flat: no phase error in the FRFs
      shaft:
        point: "pinion.shaft@0.15"
        axes: xyz
        sensitivity: 0.0
        noise_density: 2.0e-4
        bandwidth_hz: 0.0
/**/recorder:
  ros__parameters:
    chunk_size: 65536
    flush_interval_s: 0.5
    depth: 1000
    discovery_period_s: 0.1      # subscribe to the simulator's topics soon after they appear
/**/frf:
  ros__parameters:
    damping_alpha: 3.660107945929856      # the simulator's (above): the model modes' damping
    damping_beta: 3.0903872445028225e-06
/**/hammer:
  ros__parameters:
    start_delay: 2.0             # s of simulation time before the first hit: a margin for the
                                 # frf node's and recorder's subscriptions (gear-rig rig starts
                                 # the hammer once the recorder records daq/blocks)
