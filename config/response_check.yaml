# §3.1.2 dynamic comparison of DEM and RGM (Figs. 9-10): the §3.2 pair, 50 kW; the paper runs it
# at 50, 500 and 1000 rad/s (--set operating.speed=50). Web 10 mm (physics-notes: the §3.2 value).
name: response_check
materials:
  steel: {E: 2.1e11, rho: 7800.0, nu: 0.3}
pinion: &body
  shaft: {lengths: [0.05, 0.05], radii: [0.05, 0.05], nodes: 30, material: steel,
          gear_after_segment: 1}
  web: {thickness: 0.01, radial_elements: 10, circumferential_elements: 30, material: steel}
  rim: {radial_thickness: 0.015, axial_width: 0.03, nodes: 50, material: steel}
  supports:
    - {at: start, type: bearing, k_ux: 1.0e8, k_uy: 1.2e9, k_uz: 1.2e9, k_thy: 5.0e7, k_thz: 5.0e7}
    - {at: end, type: bearing, k_ux: 1.0e8, k_uy: 1.2e9, k_uz: 1.2e9, k_thy: 5.0e7, k_thz: 5.0e7}
  teeth: {count: 70, face_width: 0.03}
gear: *body
mesh:
  normal_module: 0.003
  pressure_angle_deg: 20.0
  helix_angle_deg: 12.0        # mean mesh stiffness from ISO 6336-1 (mean_stiffness unset)
operating: {speed: 500.0, power: 5.0e4}
