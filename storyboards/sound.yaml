# yaml-language-server: $schema=../docs/storyboard.schema.json
# A sound track: output.audio names a sound file (here four bell notes, made by
# storyboards/make_assets.py), muxed into the MP4 as AAC: cut at the video's end,
# silence after the sound ends. The ball lands on each note (0.5 s, 1.5 s, 2.5 s,
# 3.5 s): in-quad falls arrive at the floor, out-quad rises leave it. The sound's
# offset could shift it against the picture ({file, offset: 0.1s, volume: 0.8}).
version: 1
title: A ball lands on every note
output:
  size: [640, 360]
  fps: 30
  duration: 4s
  background: "#1d2330"
  audio: {file: sound/chime.wav, offset: 0s, volume: 1}
render:
  shading: phong
camera:
  position: [0, 1.4, 6]
  look_at: [0, 0.9, 0]
  fov: 40
lights:
  sun: {type: directional, direction: [0.4, -1, -0.6]}
materials:
  rubber: {color: "#4fb3a9", specular: 0.6, shininess: 24}
  floor: {color: "#c8c8c8", specular: 0.1}
objects:
  ground: {mesh: {plane: {size: [30, 30]}}, material: floor}
  ball:
    mesh: {icosphere: {subdivisions: 4, radius: 0.4}}
    material: rubber
    position: [-1.8, 2.2, 0]
keyframes:
  - at: 0s
  - at: 0.5s
    label: the first note
    ball: {position: {value: [-1.2, 0.4, 0], ease: in-quad}}
  - at: 1s
    ball: {position: {value: [-0.6, 1.6, 0], ease: out-quad}}
  - at: 1.5s
    label: the second
    ball: {position: {value: [0, 0.4, 0], ease: in-quad}}
  - at: 2s
    ball: {position: {value: [0.6, 1.3, 0], ease: out-quad}}
  - at: 2.5s
    label: the third
    ball: {position: {value: [1.2, 0.4, 0], ease: in-quad}}
  - at: 3s
    ball: {position: {value: [1.6, 1.0, 0], ease: out-quad}}
  - at: 3.5s
    label: the fourth, and it rests
    ball: {position: {value: [2.0, 0.4, 0], ease: in-quad}}
