# The Cornell box with something for every effect of distribution ray tracing: a glossy sphere
# on the short block, a glass sphere, a sphere moving over the shutter, and a thin lens focused
# on the tall block. The box itself comes from cornell-box.yaml, lights included.
camera:
  type: thin-lens
  eye: [278, 273, -800]
  look_at: [278, 273, 0]
  up: [0, 1, 0]
  fov: 39.3
  aperture: 8
  focus_distance: 1100
background: [0.35, 0.35, 0.38]
materials:
  gold: {type: glossy, color: [0.9, 0.7, 0.35], exponent: 60}
  glass: {type: dielectric, ior: 1.5}
  blue: {type: diffuse, color: [0.2, 0.3, 0.8]}
objects:
  - {name: box, scene: cornell-box.yaml}
  - {name: glossy-sphere, material: gold, sphere: {center: [186, 235, 170], radius: 70}}
  - {name: glass-sphere, material: glass, sphere: {center: [420, 80, 120], radius: 80}}
  - name: moving-sphere
    material: blue
    sphere: {center: [440, 260, 90], radius: 45}
    motion: {translate: [0, 110, 0]}
