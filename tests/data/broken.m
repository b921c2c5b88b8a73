this is not a matpower case
