# actor targets
