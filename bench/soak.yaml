name: soak
# An hour and more of the three flown missions, for bench/soak.sh: circle (60 s), eight (60 s)
# and hover with its three pushes (40 s), 25 times over (4000 s).
sequence: [circle, eight, hover]
repeat: 25
