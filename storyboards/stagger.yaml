# yaml-language-server: $schema=../docs/storyboard.schema.json
# Authoring motion as animators do: groups, stagger, Bezier handles, aims, noise, cuts.
#
# Eight crates, one group, pop in from the middle out (stagger from: center, out-back:
# they overshoot and settle), later rise from the edges in and turn a quarter in a
# shuffled order (from: random, fixed by its seed). Each member's key is the key
# frame's time plus its share of the stagger: `animator explain` shows each one's.
# A ball bounces across the back: it rides on an empty (mesh: none) that carries it
# left to right, while its own height is a curve: bezier whose ground keys have
# vector handles (the sharp turn of a bounce) and whose tops keep the default
# auto-clamped handles (flat: it hangs there); its last settle has free handles.
# A turret on the right aims at the ball every frame (aim, Blender's Track To): its
# barrel's +Y axis points at it. The camera drifts with a little noise on its
# position and its look_at (different seeds, so the view turns as well as moves),
# and as the ball lands the storyboard cuts to a second camera by the turret, and back.
# Times are written relative to named key frames ("pop + 1.6s") or to the previous
# key frame ("+0.5s"); the crates rise {by: [0, 0.5, 0]} from wherever they are.
version: 1
title: "Stagger, Bezier handles, an aim, noise and a cut"
output:
  size: [960, 540]
  fps: 30
  duration: 5s
  background: "#1b2028"
render:
  shading: phong
  ambient: 0.22
  antialias: 2
camera:
  position: [0, 3.2, 10.5]
  look_at: [0, 0.8, 0]
  fov: 36
  tracks:
    position: {noise: {amplitude: [0.06, 0.04, 0], frequency: 1.2, seed: 1, octaves: 2}}
    look_at: {noise: {amplitude: [0.03, 0.03, 0], frequency: 1.2, seed: 2, octaves: 2}}
cameras:
  closeup: {position: [6.3, 1.7, -5.8], look_at: [2.5, 0.45, -1.1], fov: 44}
lights:
  sun: {type: directional, direction: [0.45, -1, -0.7], intensity: 1.05}
  fill: {type: point, position: [-5, 3, 4], range: 9, intensity: 0.35, color: "#9fc4ff"}
materials:
  floor: {color: "#39404d", specular: 0.05}
  crate: {color: "#e8a23a", specular: 0.25, shininess: 16, shading: flat}
  rubber: {color: tomato, specular: 0.6, shininess: 32}
  steel: {color: "#8d99a8", specular: 0.7, shininess: 48}
objects:
  ground: {mesh: {plane: {size: [16, 10]}}, material: floor}
  c1: {mesh: {box: {size: 0.7}}, material: crate, position: [-3.5, 0.35, 1.6], scale: 0}
  c2: {mesh: {box: {size: 0.7}}, material: crate, position: [-2.5, 0.35, 1.6], scale: 0}
  c3: {mesh: {box: {size: 0.7}}, material: crate, position: [-1.5, 0.35, 1.6], scale: 0}
  c4: {mesh: {box: {size: 0.7}}, material: crate, position: [-0.5, 0.35, 1.6], scale: 0}
  c5: {mesh: {box: {size: 0.7}}, material: crate, position: [0.5, 0.35, 1.6], scale: 0}
  c6: {mesh: {box: {size: 0.7}}, material: crate, position: [1.5, 0.35, 1.6], scale: 0}
  c7: {mesh: {box: {size: 0.7}}, material: crate, position: [2.5, 0.35, 1.6], scale: 0}
  c8: {mesh: {box: {size: 0.7}}, material: crate, position: [3.5, 0.35, 1.6], scale: 0}
  # the ball rides an empty across; its height is its own bezier curve
  carrier: {mesh: none, position: [-4.5, 0, -1.2]}
  ball:
    mesh: {icosphere: {subdivisions: 3, radius: 0.3}}
    material: rubber
    parent: carrier
    position: [0, 2.4, 0]
    tracks:
      position: {curve: bezier}
  # the turret: a mount, and a pivot (an empty) that aims its barrel at the ball
  mount: {mesh: {cylinder: {radius: 0.35, height: 0.4}}, material: steel,
          position: [4.2, 0.2, -3.2]}
  turret: {mesh: none, position: [4.2, 0.45, -3.2], aim: {at: ball, axis: y, up: z}}
  barrel: {mesh: {cone: {radius: 0.16, height: 1.4, sections: 24}}, material: steel,
           parent: turret, position: [0, 0.7, 0]}
groups:
  crates: [c1, c2, c3, c4, c5, c6, c7, c8]
keyframes:
  - at: 0s
    label: the crates wait, folded to nothing; the ball drops
  - at: 0.1s
    name: wait
    crates: {scale: 0, stagger: {each: 0.08s, from: center}}   # each holds till its turn
  - at: wait + 0.3s
    name: pop
    label: the crates pop in from the center out
    crates: {scale: 1, ease: out-back, stagger: {each: 0.08s, from: center}}
  - at: 0.75s
    label: the first bounce (vector handles make the corner)
    ball: {position: {value: [0, 0.3, 0], handles: vector}}
  - at: "+0.5s"
    ball: {position: [0, 1.45, 0]}          # a top: auto-clamped, flat
  - at: "+0.5s"
    ball: {position: {value: [0, 0.3, 0], handles: vector}}
  - at: 2s
    name: rise
    label: the crates rise from the edges in
    crates: {position: {by: [0, 0, 0]}, stagger: {amount: 0.6s, from: edges}}
  - at: "+0.1s"
    ball: {position: [0, 0.9, 0]}
  - at: rise + 0.5s
    crates: {position: {by: [0, 0.5, 0]}, ease: in-out-sine, stagger: {amount: 0.6s, from: edges}}
    ball: {position: {value: [0, 0.3, 0], handles: vector}}
  - at: "+0.3s"
    ball: {position: [0, 0.55, 0]}
  - at: "+0.3s"
    name: land
    label: cut to the turret as the ball lands; a free handle gives it a last hop
    cut_to: closeup
    ball:
      position:
        value: [0, 0.3, 0]
        handles: vector
        handle_right: [0.2s, [0, 0.12, 0]]
    carrier: {position: {value: [2.2, 0, -1.2], ease: out-quad}}
  - at: land + 0.4s
    ball: {position: [0, 0.3, 0]}
  - at: land + 0.7s
    name: back
    label: and back
    cut_to: camera
    crates: {rotation: [0, 0, 0], stagger: {each: 0.07s, from: random, seed: 3}}
  - at: back + 0.3s
    label: the crates turn a quarter, in a shuffled order
    crates: {rotation: {by: [0, 90, 0]}, ease: out-back, stagger: {each: 0.07s, from: random, seed: 3}}
  - at: 5s
    label: still
