# SAC hyperparameters per env id, rl-baselines3-zoo layout (read by agents.train).
#
# Special keys (not passed to the SAC constructor): n_timesteps, policy, n_envs, env_kwargs
# (a mapping given to gym.make), noise_type / noise_std (action noise, off-policy only).
# policy_kwargs is a zoo-style string ("dict(...)", names nn / th available) or a mapping.
# learning_rate may be "lin_<value>" for a linear decay to 0.
# Floats need a dot for YAML ("3.0e-4"; "3e-4" would be a string; agents.train converts both).
#
# Budget: SAC does one gradient step per env step (batch 256, [256, 256], one torch thread);
# measured on the 2-core CPU machine (shared): ~45 env steps/s on FreeMotion, so 100k steps take
# ~40 min with the periodic evaluations; Polishing's env is ~2x slower per step (~50 min).

JS10/FreeMotion-v0: &sac-defaults
  n_timesteps: 100000
  policy: MlpPolicy
  n_envs: 1
  learning_rate: 3.0e-4
  buffer_size: 200000
  batch_size: 256
  learning_starts: 1000
  gamma: 0.98
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs: "dict(net_arch=[256, 256])"
  env_kwargs: {}

# 150-step episodes (3 s): the step response settles within the first second.
JS10/SingularApproach-v0:
  <<: *sac-defaults

JS10/ObstacleCircling-v0:
  <<: *sac-defaults

# 300-step episodes (6 s) with contact: the slowest task per env step.
JS10/Polishing-v0:
  <<: *sac-defaults
