# A WRONG prior for the default worlds: the correlated groups are swapped
# across, so every pair of categories the default context correlates is
# uncorrelated here and every new group pairs categories the worlds keep
# apart. Same categories, levels, bands and free potentials as default.yaml;
# used to measure what a contextual planner loses with a wrong prior.
#
# SYNTHETIC PRIOR (designed potentials), see default.yaml.
context: swapped
prior: designed potentials (synthetic), groups deliberately wrong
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
  - [Mugs & Glasses, Breakfast Food]
  - [Bowls, Breakfast Drinks]
levels: {high: 2.0, medium: 1.0, low: 0.5}
bands: {near: 1.5, medium: 3.0}
free: {free: 1.3, object: 1.3}
