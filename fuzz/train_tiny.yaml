# The training config of the fuzzers' seed checkpoint (fuzz/make_corpus.sh; fuzz/fuzz_checkpoint.cc): small
# networks and replay so the seed checkpoint is a few tens of KB.
algo: brnn
hidden: 8
gru_hidden: 4
batch_size: 8
replay_capacity: 16
num_envs: 2
learning_starts: 8
checkpoint_every_episodes: 1
