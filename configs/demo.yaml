defaults:
  - common
  - _self_
preset: default              # default | paper (every stage as the paper ran it: docs/reproducing.md) | tiny (= size=tiny)
size: default                # default | tiny (tests: tiny models, few epochs); preset=paper size=tiny: both
talks: 8                     # synthetic talks (videos)
clips_per_talk: 6
eval_segments: 12            # held-out clips evaluated by `tgt eval motion`
heldout_talks: 3             # talks of the held-out synthetic corpus (another seed) the evaluation uses
lifter_epochs: 6             # short lifter training (150 batches of 32 windows each) so the demo stays within minutes
lifter_talks: 8              # talks of the lifter's own synthetic corpus (seed + 2000: other speakers)
text_talks: 150              # talks of the text models' own crowd-labelled corpus (seed + 3000); 0: the demo's talks
release_version: 0.1.0
sentences:
  - "The economy will grow into a big circle of trade around the world"
  - "I really think that we should push this idea forward together"
  - "So let me show you how small the box was and how it exploded"
