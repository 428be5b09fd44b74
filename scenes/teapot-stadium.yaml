# The teapot in a stadium, composed from the teapot and stadium generators: a glossy teapot at
# the centre of a stadium 500 times its size. (`--scene teapot-stadium` is the same geometry.)
camera:
  eye: [-8, -11, 4.5]
  look_at: [0.3, 0, 1.5]
  fov: 45
materials:
  porcelain: {type: glossy, color: [0.9, 0.85, 0.8], exponent: 200}
  concrete: {type: diffuse, color: [0.55, 0.55, 0.5]}
lights:
  - {type: point, position: [408, -571, 979], intensity: [1, 1, 1]}
  - {type: sphere, center: [200, -300, 600], radius: 40, emission: [20, 20, 18]}
objects:
  - {name: teapot, scene: "teapot:tris=20000", material: porcelain}
  - {name: stadium, scene: "stadium:tris=200000,radius=1631.25", material: concrete}
