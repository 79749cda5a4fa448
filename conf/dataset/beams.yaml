# BEAMS: generated crushed thin-walled beams standing in for TRUCK (§7.1.3): several components,
# each its own connectivity; frames = simulations x time steps. Each component frame is one
# shape, so the mean RecErr averages the component-wise errors as Table 8.4 does.
defaults:
  - dataset_schema
  - _self_
name: beams
loader: beams
params:
  n_simulations: 32
  n_timesteps: 30
  seed: 0
  components: null  # null: all six; or a list of component names (meshae.datasets.beams.COMPONENTS)
latent_dim: 10  # hr_p = 10 per patch in the thesis; one global code per component here
normalization:  # the [-1, 1] frame of Table 7.1 too, so its remeshing error is the floor of SR models here
  mode: sequence
  method: minmax
semiregular: remesh  # SR collection (prepare_sr): each sequence's template remeshed by Table 7.1's remesh jobs
