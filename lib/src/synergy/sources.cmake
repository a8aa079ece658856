# sources of the synergy layer
