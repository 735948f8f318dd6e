"""Learning by simulating (paper section 4): one grasp episode in process (execution), the rules that end
an episode once its outcome is decided (early_stop), sweeps of grasp jobs into the experience database
(sweep) and their Dask executor (cluster). Plain Python; may import planning/ and every layer below it
(control/, sim/, parameters/, robot/, infra/, the vocabulary), never experiments/, viz/ or the ROS layers."""
