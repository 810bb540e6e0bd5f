# The default context's categories and groups with stronger potentials,
# high / medium / low = 4 / 1 / 0.25: the levels the issue calls "the thesis'
# potentials" (4.3.1 names three levels and gives no numbers; 4 / 1 / 0.25 is
# a ratio of 4 between neighbouring levels, against 2 in default.yaml).
#
# SYNTHETIC PRIOR (designed potentials). The free potentials are set so that
# Gibbs-sampled 4x5 worlds hold about 15 objects, as with the default context
# (12 chains x 20 samples: mean 15.4, 5-95 % 14-16). Worlds cluster more
# strongly, and loopy BP is further from exact inference and converges less
# often under these potentials: docs/contextual-accuracy.md.
context: thesis-levels
prior: designed potentials (synthetic), levels 4 / 1 / 0.25
categories:
  - name: Mugs & Glasses
    objects: [red mug, blue mug, wine glass, tumbler, espresso cup]
  - name: Bowls
    objects: [cereal bowl, soup bowl, salad bowl, dessert bowl]
  - name: Plates
    objects: [dinner plate, side plate, saucer, serving plate]
  - name: Breakfast Food
    objects: [cereal box, oatmeal, jam jar, granola, honey jar]
  - name: Breakfast Drinks
    objects: [tea bags, coffee jar, milk carton, orange juice, cocoa tin]
groups:
  - [Mugs & Glasses, Bowls, Plates]
  - [Breakfast Food, Breakfast Drinks]
levels: {high: 4.0, medium: 1.0, low: 0.25}
bands: {near: 1.5, medium: 3.0}
free: {free: 1.9, object: 1.9}
