defaults:
  - common
  - _self_
corpus: ${ws:annotated}                 # 3D corpus whose motion the autoencoder learns (stream 3d)
stream: 3d
out: ${ws:fgd_ae}
window: 32                              # frames per window (multiple of 4)
stride: 8
latent: 32
channels: 64
epochs: 30
batch: 64
lr: 0.001
