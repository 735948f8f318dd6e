"""Planning a robot grasp (paper sections 2.1 and 4.2): the human -> BarrettHand grasp mapping (mapping),
the approach vectors a grasp is tried from (approaches) and the grasp-experience database that rates
them (experience). Plain Python; may import the vocabulary, infra/, robot/, glove/ and parameters/
(its loader), never learning/ or anything above it."""
