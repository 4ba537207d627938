// Hostile .geo (tests/data/hostile_inputs.yaml): includes another file.
Include "../../../../../../etc/hostname";
