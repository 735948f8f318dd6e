"""Simulated teacher: 18-sensor data glove + wrist tracker, demonstrators and their demonstrations.
Plain Python; may import the vocabulary, robot/, infra/ and the schema language of parameters/."""
