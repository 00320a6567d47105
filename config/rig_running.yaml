# Rig parameters, scenario "running" (§3.2: instance 1 at 500 rad/s, 50 kW):
#   python -m gear_rig.nodes.simulator --ros-args --params-file config/rig_running.yaml
#   python -m gear_rig.nodes.recorder  --ros-args --params-file config/rig_running.yaml
/**/simulator:
  ros__parameters:
    scenario: running
    model: elastic               # elastic | dem | rgm
    real_time_factor: 1.0        # 0: as fast as possible
    sample_rate: 51200.0         # Hz
    block_size: 512              # samples per daq/blocks message (10 ms)
    speed: 500.0                 # rad/s
    torque: 100.0                # N m (50 kW at 500 rad/s)
    imu_decimation: 50           # accel/<sensor> at 1024 Hz
    seed: 0
    sensors: [input_bearing]
    sensor:
      input_bearing:
        point: pinion.start      # the pinion's input-end bearing housing
        axes: xyz
        sensitivity: 0.0         # V/(m/s^2); 0: unity (m/s^2)
        noise_density: 5.0e-4    # (m/s^2)/sqrt(Hz)
        bandwidth_hz: 10000.0
/**/recorder:
  ros__parameters:
    chunk_size: 65536
    flush_interval_s: 0.5
    depth: 1000
    discovery_period_s: 0.1      # subscribe to the simulator's topics soon after they appear
