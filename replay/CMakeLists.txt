# replay targets
