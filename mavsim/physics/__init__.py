"""Physics of the MAVs: flight and hover power (:mod:`.energy`) and the radio (:mod:`.radio`)."""
