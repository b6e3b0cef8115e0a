# A mission none of tune gains' default missions resembles closely: a 3:2 Lissajous figure with a
# slow climb and a yaw swing, used to check tuned gains on a path they were not tuned for
# (docs/tuning.md).
name: lissajous
duration: 60
sinusoids:
  x: {terms: [{amplitude: 0.8, omega: 0.6}]}
  y: {terms: [{amplitude: 0.6, omega: 0.9, phase: 1.5708}]}
  z: {offset: 1.2, terms: [{amplitude: 0.3, omega: 0.3}]}
  yaw: {terms: [{amplitude: 0.4, omega: 0.3}]}
