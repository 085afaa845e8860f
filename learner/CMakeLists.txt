# learner targets
