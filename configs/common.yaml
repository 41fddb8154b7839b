# Shared by every command (each primary config lists `common` first in its defaults).
work: ./tgt-work      # the workspace: default inputs and outputs of every stage live here
overwrite: false      # a stage refuses to replace an existing artifact unless this is true
seed: 0               # every random choice is seeded from this
device: auto          # auto | cpu | cuda
workers: 2            # process-pool size for per-video work
log_level: INFO
