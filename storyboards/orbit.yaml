# yaml-language-server: $schema=../docs/storyboard.schema.json
# Parents: a moon orbits a planet that orbits a star. Each object turns about its
# own origin and carries its children with it (world = parent x local), so the
# moon's circling loops come from two simple spins, the year's and the planet's
# day, neither of which knows about the other. The star is a point light inside a
# sphere that glows (emission: light the surface gives off itself, unlit; the
# sphere's surface faces away from the light inside it). The light falls off as
# 1 / (1 + (d / range)^2) and casts shadows (a cube map around it): the star's
# sphere does not cast, or it would hide its own light, but the moon's shadow
# crosses the planet each time the moon passes between it and the star, and the
# planet eclipses the moon half a month later.
version: 1
title: A planet with a moon, round a star
output:
  size: [640, 480]
  fps: 30
  duration: 8s
  background: "#05060a"
render:
  shading: phong
  ambient: 0.15
camera:
  position: [0, 7, 10]
  look_at: [0, 0, 0]
  fov: 45
lights:
  star_light: {type: point, position: [0, 0, 0], range: 8, intensity: 1.5, color: "#fff4d6",
               shadows: true}
materials:
  rock: {color: "#5a8bd6", specular: 0.3, shininess: 16}
  dust: {color: "#b0aaa0", specular: 0.1}
  glow: {color: "#fff4d6", diffuse: 0, specular: 0, emission: "#ffd98a", emission_strength: 1}
objects:
  star:
    mesh: {icosphere: {subdivisions: 3, radius: 0.7}}
    material: glow
    cast_shadows: false
    receive_shadows: false
  orbit: {mesh: {icosphere: {subdivisions: 1, radius: 0.01}}, material: dust, visible: false}
  planet:
    mesh: {icosphere: {subdivisions: 3, radius: 0.5}}
    material: rock
    parent: orbit
    position: [4, 0, 0]
  moon:
    mesh: {icosphere: {subdivisions: 2, radius: 0.15}}
    material: dust
    parent: planet
    position: [1, 0, 0]
keyframes:
  - at: 0s
    label: the planet starts its year; the moon is on its far side
  - at: 2s
    label: a quarter of the year, behind the star; the planet has turned once
    orbit: {rotation: [0, 90, 0]}
    planet: {rotation: [0, 360, 0]}
  - at: 4s
    label: half a year, on the other side of the star
    orbit: {rotation: [0, 180, 0]}
    planet: {rotation: [0, 720, 0]}
  - at: 6s
    label: three quarters, passing in front
    orbit: {rotation: [0, 270, 0]}
    planet: {rotation: [0, 1080, 0]}
  - at: 8s
    label: one year; the planet has turned four times, carrying the moon round with it
    orbit: {rotation: [0, 360, 0]}
    planet: {rotation: [0, 1440, 0]}
