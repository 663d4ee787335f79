# yaml-language-server: $schema=../docs/storyboard.schema.json
# Light and shadow: a ball bounces on a floor and rolls past a block, under the sun and
# a spot light, both with shadows (render.shadows: soft edges, a filter radius of 2
# texels). Each light draws the scene into a shadow map of its own before the frame:
# the sun an orthographic map fitted to what the camera sees, the spot a perspective
# map over its cone. The shadows are what put the ball on the floor: as it falls, its
# shadows run in to meet it at every bounce. The spot's cone (inner_angle: full light;
# outer_angle: none) narrows as the ball rolls into it.
version: 1
title: A ball bounces under the sun and a spot
output:
  size: [640, 360]
  fps: 30
  background: "#1b1f2a"
render:
  shading: phong
  ambient: 0.2
  shadows: {map_size: 2048, softness: 2}
camera:
  position: [0.5, 2.4, 6.5]
  look_at: [0.2, 0.6, 0]
  fov: 40
lights:
  sun: {type: directional, direction: [0.9, -1, -0.35], intensity: 0.8, shadows: true}
  spot:
    type: spot
    position: [3.2, 3.6, 1.2]
    direction: [-0.75, -1, -0.3]
    inner_angle: 16
    outer_angle: 30
    range: 8
    intensity: 1.6
    color: "#ffe2b8"
    shadows: true
materials:
  rubber: {color: "#3f7fd8", specular: 0.5, shininess: 32}
  floor: {color: "#d9d5cd", specular: 0.05}
  stone: {color: "#b9865a", specular: 0.1}
objects:
  ground: {mesh: {plane: {size: [16, 10]}}, material: floor}
  block: {mesh: {box: {size: [0.8, 1.2, 0.8]}}, material: stone, position: [1.9, 0.6, -1.1],
          rotation: [0, 30, 0]}
  ball:
    mesh: {icosphere: {subdivisions: 4, radius: 0.5}}
    material: rubber
    position: [-1.6, 2.6, 0.3]
keyframes:
  - at: 0s
    label: the ball is held up high; its shadows lie far from it
  - at: 1.6s
    label: it drops and bounces to rest on its shadows
    ball: {position: {value: [-1.6, 0.5, 0.3], ease: out-bounce}}
  - at: 2s
    label: a pause
    ball: {position: [-1.6, 0.5, 0.3], rotation: [0, 0, 0]}   # at rest, not yet turning
    spot: {outer_angle: 30, inner_angle: 16}   # it narrows as the ball rolls, not before
  - at: 4s
    label: it rolls into the spot, which narrows
    ease: in-out-cubic
    ball: {position: [0.4, 0.5, 0.3], rotation: [0, 0, -229.2]}
    spot: {outer_angle: 22, inner_angle: 12}
