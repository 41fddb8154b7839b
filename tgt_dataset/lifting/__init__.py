"""2D-to-3D lifting: a temporal lifter (dilated temporal convolutions over the 2D sequence, the default) and the
Martinez et al. (2017) frame baseline, trained on projected 3D motion, with confidence-weighted filters
(docs/lifting.md, docs/decisions/temporal-lifter.md)."""
