# yaml-language-server: $schema=../docs/storyboard.schema.json
# Eases: how time flows between key frames. A ball drops onto the floor with
# out-bounce (the ease arrives at its key), rolls to the right with in-out-cubic
# while turning as a rolling ball does (2 units at radius 0.5 is 229.2 degrees),
# and the camera swings round as the light warms to evening.
version: 1
title: A ball drops, bounces and rolls
output:
  size: [640, 360]
  fps: 30
  background: "#1d2330"
render:
  shading: phong
camera:
  position: [0, 1.5, 6]
  look_at: [0, 1, 0]
  fov: 45
lights:
  sun: {type: directional, direction: [0.5, -1, -0.6], color: white}
  fill: {type: point, position: [-3, 2, 3], intensity: 0.4, range: 6}
materials:
  rubber: {color: tomato, specular: 0.6, shininess: 24}
  floor: {color: "#c8c8c8", specular: 0.1}
objects:
  ground: {mesh: {plane: {size: [30, 30]}}, material: floor}
  ball:
    mesh: {icosphere: {subdivisions: 4, radius: 0.5}}
    material: rubber
    position: [-2, 2.5, 0]
keyframes:
  - at: 0s
    label: the ball is held up high
  - at: 1.5s
    label: it drops and bounces to rest
    ball: {position: {value: [-2, 0.5, 0], ease: out-bounce}}
  - at: 2s
    label: a pause
    ball: {position: [-2, 0.5, 0], rotation: [0, 0, 0]}   # at rest, not yet turning
  - at: 4s
    label: it rolls two units to the right
    ease: in-out-cubic
    ball: {position: [0, 0.5, 0], rotation: [0, 0, -229.2]}
    sun: {color: "#ffc890"}
    camera: {position: [2.5, 1.8, 5]}
