# Rig parameters, scenario "modal-test" (§3.1.1: the thin-web piece, clamped ends, at rest):
#   python -m gear_rig.nodes.simulator --ros-args --params-file config/rig_modal_test.yaml
/**/simulator:
  ros__parameters:
    scenario: modal-test
    model: elastic
    real_time_factor: 1.0
    sample_rate: 51200.0
    block_size: 512
    speed: 0.0
    torque: 0.0
    imu_decimation: 50
    seed: 0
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
