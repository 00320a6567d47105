# §3.1.2 model comparison (paper Table 2): a helical pair, simply supported shaft ends.
# Helix angle overridable: --set mesh.helix_angle_deg=18
name: dem_vs_rgm
materials:
  steel: {E: 2.1e11, rho: 7800.0, nu: 0.3}
pinion: &body
  shaft: {lengths: [0.1, 0.1], radii: [0.02, 0.02], nodes: 30, material: steel,
          gear_after_segment: 1}
  web: {thickness: 0.01, radial_elements: 10, circumferential_elements: 30, material: steel}
  rim: {radial_thickness: 0.015, axial_width: 0.015, nodes: 50, material: steel}
  supports:
    - {at: start, type: simply_supported}
    - {at: end, type: simply_supported}
  teeth: {count: 50, face_width: 0.015}
gear: *body
mesh:
  normal_module: 0.003
  pressure_angle_deg: 20.0
  helix_angle_deg: 6.0
  mean_stiffness: 6.39e8       # the paper's value for Table 2
operating: {speed: 0.0}
