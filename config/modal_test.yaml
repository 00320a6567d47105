# §3.1.1 modal test piece (paper Table 1): one thin-web gear body on a shaft clamped at both ends.
name: modal_test
materials:
  steel: {E: 2.1e11, rho: 7800.0, nu: 0.3}
pinion:
  shaft:
    lengths: [0.3, 0.3]        # two 0.3 m segments; the gear body sits at their joint
    radii: [0.01, 0.01]
    nodes: 30                  # the paper's count; elements shared out so a node carries the web
    material: steel
    gear_after_segment: 1
  web:
    thickness: 0.005
    outer_radius: 0.1875       # R_W: the rim's neutral line (paper §2.3.4)
    radial_elements: 10
    circumferential_elements: 30
    material: steel
  rim:
    radial_thickness: 0.015
    axial_width: 0.015
    nodes: 50
    material: steel
  supports:
    - {at: start, type: clamped}
    - {at: end, type: clamped}
operating:
  speed: 0.0
