defaults:
  - common
  - _self_
name: ???                                # yoon2019 (Yoon et al. 2019, text) | gesticulator (Kucherenko et al. 2020, speech + text)
corpus: ${ws:lifted}                     # corpus with 3D motion and word timings (the workspace's lifted corpus)
audio_dir: ${ws:synth}/audio             # the talks' speech, <video>.wav (gesticulator needs it; yoon2019 does not)
out: ${ws:baselines}/${name}             # the model folder: model.pt, config.json, segments.json, losses.json
split: auto                              # segments trained on: auto (train when the corpus has splits, else all) | train | val | test | all
stream: 3d                               # pose stream learnt (canonical skeleton, root-relative metres)
fps: 25                                  # motion frame rate (eval motion's and study export's); other corpora are resampled
encoder: null                            # text encoder: null = packaged MiniLM (yoon2019: its token embeddings; gesticulator: its
                                         #   last layer in context), a local BERT folder, or tiny (tests)
epochs: null                             # null: the model's own (below); a number replaces it
threads: 1                               # torch CPU threads (0: torch's default); 1 is far faster on shared cores
max_segments: 0                          # 0: every segment of the split
progress: true                           # progress bar
yoon2019:                                # the authors' release (Co-Speech_Gesture_Generation, config/seq2seq.yml)
  hidden: 200
  layers: 2
  dropout: 0.1
  n_poses: 40                            # frames per window
  n_pre_poses: 10                        # seed frames (the previous window's end when generating)
  stride: 10
  epochs: 100
  batch_size: 64
  lr: 0.0005
  l1_weight: 20.0                        # loss = 20 L1 + 0.1 continuity + 0.5 variance
  cont_weight: 0.1
  var_weight: 0.5
gesticulator:                            # the authors' release (gesticulator, config/default_model_config.yaml)
  n_mels: 64                             # log mel spectrogram, 100-7500 Hz
  past_context: 10                       # speech frames before ...
  future_context: 20                     # ... and after each predicted frame
  sequence_length: 40
  speech_enc_frame_dim: 124
  full_speech_enc_dim: 612
  first_l_sz: 256
  n_prev_poses: 3                        # FiLM conditioning on the 3 previous poses
  dropout: 0.2
  dropout_multiplier: 4.0
  vel_coef: 0.6                          # loss = MSE + 0.6 velocity MSE
  n_epochs_with_no_autoregression: 7
  teacher_period: 16                     # true previous poses on 2 of every 16 frames
  epochs: 50
  batch_size: 64
  lr: 0.0001
