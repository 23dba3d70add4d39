"""Battery sorties: the split along the tour, the VRP, and the choice between them."""
