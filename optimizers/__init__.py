"""Optimisers for expensive black-box problems behind one ask/tell interface."""
