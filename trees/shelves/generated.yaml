# A generated shelf: 6 objects besides the target, which stands behind two of them.
name: six-deep
generate: {objects: 6, target_depth: 2, seed: 3}
