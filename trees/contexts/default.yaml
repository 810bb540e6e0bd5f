# The co-occurrence prior of the thesis' simulations (chapter 4.5): five
# categories of breakfast things in two correlated groups.
#
# SYNTHETIC PRIOR. The thesis "designed factor potentials that resulted in
# environments with clustered groups of correlated categories" and gives no
# numbers; these levels are ours, chosen so that Gibbs-sampled 4x5 worlds hold
# about 15 objects (the thesis' 14-16) with correlated categories clustered,
# and loopy BP stays close to exact inference (docs/context-format.md).
context: default
prior: designed potentials (synthetic)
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
levels: {high: 2.0, medium: 1.0, low: 0.5}
bands: {near: 1.5, medium: 3.0}    # cell-centre distance: <= 1.5 near, <= 3 medium, beyond far
free: {free: 1.3, object: 1.3}     # free/free and free/object pair potentials
