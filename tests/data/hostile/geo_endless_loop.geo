// Hostile .geo (tests/data/hostile_inputs.yaml): a loop that never ends in any reasonable time.
x = 0;
For i In {1 : 1e15}
  x = x + 1;
EndFor
