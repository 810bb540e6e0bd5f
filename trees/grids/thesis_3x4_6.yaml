# A 3x4 grid with 6 objects, the setting of thesis Fig. 3.3 (the thesis does
# not give its exact placement; this one takes 3 planning iterations, 5 moves at H0 = 2).
# Top line = back row, bottom line = front row (the camera looks from below).
name: thesis-3x4-6
layout:
  - ". o . o"
  - "o . o ."
  - "o . . o"
