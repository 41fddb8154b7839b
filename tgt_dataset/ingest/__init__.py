"""Ingest: one adapter per source format into the corpus artifact (docs/ingest.md). The CLI calls
`tgt_dataset.ingest.stage:ingest_command`; `kinect.py` is the Kinect CSV reader the motion stage shares."""
