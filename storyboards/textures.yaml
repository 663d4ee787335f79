# yaml-language-server: $schema=../docs/storyboard.schema.json
# Surfaces and output: a die (a mesh file with its own texture: die.obj names die.mtl,
# whose map_Kd is die.png) turns on a tiled floor (a checkerboard repeated 6 x 6 across
# the plane's UVs, scrolled by keying texture.offset), while a puck shoots past fast
# enough for the motion blur to smear it (8 renders a frame, a 180-degree shutter).
# The background is transparent: the WebM keeps straight alpha from coverage, ready
# to lay over other footage. The assets are made by storyboards/make_assets.py.
version: 1
title: A die on a tiled floor, over nothing
output:
  size: [640, 360]
  fps: 30
  duration: 4s
  loop: true
  background: transparent
  file: renders/textures.webm
render:
  shading: phong
  antialias: 2
  motion_blur: {samples: 8, shutter: 0.5}
camera:
  position: [0, 2.4, 5.2]
  look_at: [0, 0.4, 0]
  fov: 40
lights:
  sun: {type: directional, direction: [-0.4, -1, -0.5]}
  fill: {type: point, position: [3, 2, 3], intensity: 0.5, range: 8}
materials:
  tiles:
    color: white
    specular: 0.1
    texture: {file: textures/checker.png, repeat: [6, 6], filter: trilinear}
  felt: {color: "#e07a3f", specular: 0.4, shininess: 32}
objects:
  floor: {mesh: {plane: {size: [6, 6]}}, material: tiles}
  die:
    mesh: {file: meshes/die.obj}
    material: {specular: 0.3, shininess: 24}
    position: [0, 0.5, 0]
  puck:
    mesh: {cylinder: {radius: 0.25, height: 0.15}}
    material: felt
    position: [-4, 0.08, 1.4]
keyframes:
  - at: 0s
    label: the die shows its one; the puck waits off stage
    die: {rotation: [0, 0, 0]}
  - at: 1s
    label: the puck shoots past in half a second
    puck: {position: [-4, 0.08, 1.4]}
  - at: 1.5s
    puck: {position: [4, 0.08, 1.4]}
  - at: 4s
    label: one full turn; the floor's tiles have slid by one repeat
    die: {rotation: [0, 360, 0]}
    tiles: {texture: {offset: [1, 0]}}
