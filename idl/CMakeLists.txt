# idl targets
