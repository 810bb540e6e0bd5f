# A generated scene: the generator's arguments instead of a brick list.
# Same arguments, same bricks (the generator is seeded).
name: dense-generated
generate: {n_bricks: 18, density: 857.1, piled: 4, seed: 4, yaw: random}
