"""MAVLink: the MAVSDK client (:mod:`.client`) and the simulated vehicle (:mod:`.vehicle`) around ``sitl``."""
