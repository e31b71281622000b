# PPO hyperparameters per env id, rl-baselines3-zoo layout (read by agents.train).
#
# Special keys (not passed to the PPO constructor): n_timesteps, policy, n_envs, env_kwargs
# (a mapping given to gym.make). policy_kwargs is a zoo-style string ("dict(...)", names nn / th
# available) or a mapping. learning_rate and clip_range may be "lin_<value>" (linear decay to 0).
# Floats need a dot for YAML ("3.0e-4"; "3e-4" would be a string; agents.train converts both).
#
# Budget: two SubprocVecEnv workers plus the update (10 epochs over 2048 samples) gave 311 env
# steps/s on FreeMotion on the 2-core machine (shared), so 400k steps take ~25 min with the
# periodic evaluations; Polishing's env is ~2x slower per step, hence 300k there (~35 min).
# One rollout = n_steps * n_envs = 2048 samples; batch_size divides it.
# log_std_init -2: initial action std 0.14; with std 0.37 the stochastic policy improved while the
# deterministic one got worse (noise in the force offset and Kd raises every impact peak).
# ortho_init: SB3 scales the action head by 0.01, so a fresh residual policy acts as the baseline.

JS10/FreeMotion-v0: &ppo-defaults
  n_timesteps: 400000
  policy: MlpPolicy
  n_envs: 2
  n_steps: 1024
  batch_size: 128
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-2.0, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[256, 256], vf=[256, 256]))"
  # Residual RL: actions are residuals on the tuned thesis action (baselines/thesis.py), so a
  # fresh policy starts at the baseline and training improves on it.
  # residual_scale per action dimension: offsets (3) +-2 mm (feed-forward against the unmodelled
  # friction), stiffness fixed (the baseline is at the top of its range), zeta at a quarter range.
  env_kwargs: {residual_base: {kp: 2500.0}, residual_scale: [0.1, 0.1, 0.1, 0, 0, 0, 0.25]}

# The stiffness residual reaches k_p 40 (scale 1): a policy that lowers k_p while the step's error
# is large keeps joint 2 off its torque limit (the peak-torque metric, the saturation reward).
JS10/SingularApproach-v0: &ppo-singular
  <<: *ppo-defaults
  n_timesteps: 150000
  env_kwargs: {residual_base: {kp: 400.0}, residual_scale: [0.25, 0.25, 0.25, 1.0, 1.0, 1.0, 0.5]}

# On the OSC with the null-space joint-limit potential (beyond the thesis: the thesis's laws end an
# episode in ten at a joint limit or the obstacle, and the action space cannot reach the null
# space), k_o and its gain as in baselines/thesis.py's obstacle-on-joint-limits; the policy
# learns feed-forward offsets (+-2 mm) and the damping ratio, as on FreeMotion.
JS10/ObstacleCircling-v0: &ppo-obstacle
  <<: *ppo-defaults
  n_timesteps: 150000
  # Since 2026-12-16 (the best thesis variant is obstacle-on-thesis-psps, 51.9 mm clearance): the segment
  # PSPs with k_o 2e-2 and the joint-limit potential at 400 (tuning seeds: 55.3 mm, 0.53 mm RMSE, no early
  # end; k_o 2e-2 at gain 200 ends 2 in 10 at a joint limit). The thesis's PSPs at k_o 20, tried first,
  # gave 58 mm but 0.67-0.70 mm RMSE after training (the policies' offsets did not win back what the
  # stronger potential costs). Before: k_o 1e-2, gain 200 (51 mm), as obstacle-on-joint-limits.
  # Since 2026-12-20 (session 14; the best thesis variant is the obstacle law as printed, obstacle-on-thesis-literal,
  # 61.1 mm on the bench, where the policies on the segment PSPs kept 56.5 mm): the base potential is that law at k_o 4
  # and 0.6 m, as on -v1 (its zero residual keeps 62.8 mm at 0.48 mm RMSE on the validation seeds 2_000_000..). The
  # shipped seeds were fine-tuned 150k steps from the previous ones on it (--init-from, --hyperparams
  # learning_rate=lin_1.0e-4; each .json names the file and its SHA-256): 0.19-0.21 mm at 62.8 mm on those seeds, where
  # the previous weights on the new base gave 0.34-0.40 mm.
  env_kwargs:
    obstacle_points: thesis
    obstacle_inertia: tool
    obstacle_gain: 4.0
    obstacle_influence: 0.6
    joint_limit_gain: 400.0
    residual_base: {kp: 2500.0}
    residual_scale: [0.1, 0.1, 0.1, 0, 0, 0, 0.25]

JS10/Polishing-v0: &ppo-polishing
  <<: *ppo-defaults
  n_timesteps: 300000
  gamma: 0.99
  # Learning rate decayed linearly to 0: at a constant 3e-4 the deterministic policy swung between
  # consecutive evaluations (force RMSE 0.34 -> 0.85 N between 190k and 200k on one seed), so the
  # final model was wherever the last update left it.
  learning_rate: lin_3.0e-4
  # The policy learns the approach on the tuned eq. 4.19 baseline (Kd 100, eps_th 0.05 m, both held:
  # their noise makes the impact peak vary by several N and drowns the force offset's effect)
  # through the force set-point offset (whole range, +-4 N: pushing harder far from the workpiece
  # shortens the approach, easing in the last millimetres before contact lowers the impact,
  # benchmarks/scripted_approach.py) and the after-impact Kd (whole range); offsets, stiffness and
  # zeta stay at the thesis values; x, y offsets within +-0.5 mm (residual scale 0.025 of the 20 mm
  # bound: a feed-forward against the pad's friction, as on FreeMotion; at larger scales their
  # exploration noise cost path RMSE) with the path term 20 x (at 1 x, -0.003 per step for a 0.3 mm
  # error, it gave no signal).
  # gSDE (state-dependent exploration, noise resampled every 8 steps): the push-then-ease shape is
  # a function of the gap, which per-step Gaussian noise (averaged over the ~13 steps of the
  # final millimetres) never tried; log_std_init -3.5 gives an initial action std of ~0.16.
  # The impact term weighs 0.8 per N (4 x the env's default): at 0.2 per N the time term makes a
  # harder, faster approach the better trade, and at 0.5 per N the policies, trained to the end
  # of the decayed learning rate, touched at the baseline's impact (21-25 N) 0.5-0.8 s sooner;
  # the force term 4 x (0.2 per N of error in contact):
  # at 1 x the policies touched at 5-6 N and held the contact force 0.8-0.9 N RMS off the set-point;
  # the approach-time term 2 x (-0.2 per step before contact): at 1 x, hovering just above the
  # workpiece for the whole episode (-28 per episode) paid about as well as touching and holding
  # the force (-26 to -33), and two seeds in three collapsed to it.
  use_sde: true
  sde_sample_freq: 8
  # squash_output (tanh on the gSDE action): without it one seed in three collapsed to the eased
  # bound of the force offset, where the env's clip of the residual gives no gradient, and stopped
  # touching the workpiece; target_kl 0.03 against it slowed learning to the baseline's point
  # (22 N at 2.4 s at 110k) and was dropped.
  policy_kwargs: "dict(log_std_init=-3.5, ortho_init=True, squash_output=True, activation_fn=nn.Tanh, net_arch=dict(pi=[256, 256], vf=[256, 256]))"
  env_kwargs:
    residual_base: {kp: 2500.0, kd_approach: 100.0, approach_threshold: 0.05}
    residual_scale: [0.025, 0.025, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1.0, 0, 1.0, 0]
    reward_weights: {impact: 4.0, force: 4.0, approach_time: 2.0, path: 20.0}

# -v1 (a new plant per episode, js10_env/randomization.py): the v0 settings, first as they are, so
# that what the randomization changes is measured on its own. The policy sees what a real robot
# measures (joint state, F/T, the reference), never the sampled plant.
# Since 2026-12-18: with the observation extras (the position error in mm, its leaky integral, tau 0.5 s,
# and the previous action; js10_env/observation.py), so that the policy can tell the plant's friction from its
# consequences: trained on the v0 settings without them, the policies kept a memorised friction offset (0.61 mm
# RMSE on the exact plant, against 0.0097 mm for the thesis controller). 200k steps (the pilot, seed 0, had
# reached 0.052 mm nominal and 0.153 mm exact by then; ~10 min per seed with --vec native beside another run).
# Since 2026-12-19: the residual is on the thesis action plus an integral servo on the set-point
# (offset_servo_gain 30 1/s, incremental offsets at +-10 mm/s per unit residual), with the observed error at the
# measured state's time (observation_reference_time; the default observes a 0.29 mm lead along the path that no
# plant has) and the held offset in the observation. Pilots (seed 0, 200k steps, exact / nominal, mm): the
# 2026-12-18 settings with the measured-time reference 0.142 / 0.062; incremental offsets without the servo
# 0.064 / 0.065; with the servo 0.037 / 0.061 (the servo alone: 0.0012 / 0.077, benchmarks/integral_servo.py).
JS10/FreeMotion-v1:
  <<: *ppo-defaults
  n_timesteps: 200000
  env_kwargs:
    residual_base: {kp: 2500.0}
    residual_scale: [0.5, 0.5, 0.5, 0, 0, 0, 0.25]
    offset_mode: incremental
    offset_servo_gain: 30.0
    observation_reference_time: measurement
    observation_extras: [position_error_mm, position_error_integral, set_point_offset_mm, previous_action]

JS10/SingularApproach-v1:
  <<: *ppo-singular

# ObstacleCircling-v1 has the null-space actions (js10_env/actions.py): 17 dims, the v0 layout's 7
# (offsets 3, log-stiffness 3, zeta) and then log k_o, log f(X_o), log joint-limit gain, 6 posture
# offsets, posture gain. The residual base is the controller below at action 0 (k_o 4e-2, joint-limit
# gain 400, posture off at -1). residual_scale: the v0 part as on v0 (stiffness fixed);
# log k_o 0.5 (4e-2 x 10^+-0.5), log f(X_o) 1.0 (0.15 m x 2^+-1: 0.075..0.3 m), the
# joint-limit gain 0.5 (400 x 10^+-0.5: 126..1265; the policy cannot switch it off), posture offsets 1.0
# (the whole +-0.5 rad per joint from the start configuration), posture gain 2.0 (from its base -1:
# off for a residual <= 0, the whole 0-25 1/s^2 for residuals 0..1, so a fresh policy, whose mean
# residual is ~0, starts at the baseline). All of them act in the null space of the tool's position
# task (docs/obstacle.md).
JS10/ObstacleCircling-v1: &ppo-obstacle-v1
  <<: *ppo-obstacle
  # Since 2026-12-16 (the best thesis variant is obstacle-on-thesis-psps): the segment PSPs with k_o 4e-2
  # and the joint-limit potential at 400 (84 mm clearance at 0.72 mm RMSE on the training-eval seeds
  # 500_000.., against 75 mm and 0.69 mm for obstacle-on-thesis-psps); the log k_o action then spans
  # 1.3e-2..1.3e-1. Before: k_o 1e-2, gain 200.
  # Since 2026-12-18: with the observation extras of FreeMotion-v1 (there: why); the previous action has 17 values here.
  # Since 2026-12-19: the integral servo, incremental offsets and the measured-time reference of FreeMotion-v1
  # (there: why). Pilot (seed 0, 150k steps): exact 0.040 mm, nominal 0.081 mm at 88.1 mm clearance (the
  # 2026-12-18 settings: 0.140 and 0.069 mm; the servo alone 0.0026 and 0.094 mm).
  # Since 2026-12-19 (later): the shipped seeds are those 150k-step policies fine-tuned 150k steps more at
  # learning_rate lin_1.0e-4 (js10 train ... --init-from agents/policies/ObstacleCircling-v1/ppo_seed<S>.zip of
  # commit 0e8cb80, --hyperparams learning_rate=lin_1.0e-4; each .json names the file and its SHA-256). On the
  # validation seeds 2_000_000.. (30 randomized episodes) they track at 0.084 / 0.091 / 0.086 mm against
  # 0.097 / 0.098 / 0.097 before, at the same clearance (85.6-86.0 mm); the servo alone 0.115 mm.
  # Since 2026-12-20 (the best thesis variant is the obstacle law as printed, obstacle-on-thesis-literal: 96.0 mm
  # clearance on the bench's nominal and randomized plants, where these policies kept 89 mm): the base potential is
  # that law, the thesis's PSPs with eq. 4.6's Lambda(X) as the tool's, at k_o 4 (the variant's 1; its zero residual
  # keeps 98 mm at 0.13-0.15 mm RMSE on the bench seeds, 97 mm at k_o 2) and influence 0.6 m; the shipped seeds were
  # fine-tuned 150k steps from the previous ones on it (--init-from, learning_rate lin_1.0e-4). The log k_o action
  # now spans 1.3..12.6 and the log f(X_o) one 0.3..1.2 m.
  env_kwargs:
    obstacle_points: thesis
    obstacle_inertia: tool
    obstacle_gain: 4.0
    obstacle_influence: 0.6
    joint_limit_gain: 400.0
    residual_base: {kp: 2500.0}
    residual_scale: [0.5, 0.5, 0.5, 0, 0, 0, 0.25, 0.5, 1.0, 0.5, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 2.0]
    offset_mode: incremental
    offset_servo_gain: 30.0
    observation_reference_time: measurement
    observation_extras: [position_error_mm, position_error_integral, set_point_offset_mm, previous_action]

# ObstacleCircling-v2 is -v1 with the tool starting at -60..-30 deg on the circle, so that the closest approach to
# the sphere is the sweep (docs/obstacle.md): the same spaces, the same base and residual scales.
JS10/ObstacleCircling-v2:
  <<: *ppo-obstacle-v1

# Since 2026-12-19: fine-tuned from the -v0 policies (js10 train ... --init-from agents/policies/Polishing/ppo_seed<S>.zip,
# seed S from -v0 seed S), 150k steps, rollouts of 8192 samples (n_steps 4096 x 2 envs), batch 256, 5 epochs and the
# learning rate decayed from 1e-4: trained from scratch on the -v1 plants with the -v0 settings, every seed ended worse
# than its zero residual (33.5 N at 4.0 s, force RMSE 3.6 N nominal); from scratch with these larger rollouts and the
# smaller rate it stayed near it (21 N at 2.6 s, 0.57 N), with the observation extras too (19 N at 3.0 s, 0.55 N;
# 17 N at 3.1 s with the approach-time term 5x): slower than the baseline every time. The -v0 policies themselves
# score 16 N at 2.0 s and 0.31 N on the nominal plant and 31 N at 1.9 s and 0.74 N on the randomized split (seed 0).
# Since 2026-12-19 (second change): with the integral servo on the force set-point (force_servo_gain 20 1/s, from 0.2 s
# after contact). Under the policy shipped before (seed 0, not retrained; python benchmarks/force_servo.py --policy
# shipped:Polishing-v1/ppo_seed0 --gains 0 20, run before it was replaced) it took the force RMSE from 0.344 to 0.079 N
# on the exact plant, 0.320 to 0.195 nominal, 0.643 to 0.240 randomized and 13.6 to 9.7 on the heavy payload, noisy_ft
# unchanged (0.74 -> 0.75); the fine-tune from the -v0 policies is then as before.
# Since 2026-12-19 (third change): every seed fine-tunes the -v0 seed-1 policy (--init-from
# agents/policies/Polishing/ppo_seed1.zip for seeds 0, 1, 2), the -v0 policy with the lowest impact on the -v1
# randomized plants on validation seeds 2_000_000.. (python benchmarks/polishing_init_selection.py: 20.2 N against
# 29.1 and 40.1 N); fine-tuning each seed from its own -v0 policy had kept its approach, and the pooled randomized
# impact (30.5 N) did not beat the baseline's. docs/agents.md has the numbers.
JS10/Polishing-v1:
  <<: *ppo-polishing
  n_timesteps: 150000
  n_steps: 4096
  batch_size: 256
  n_epochs: 5
  learning_rate: lin_1.0e-4
  env_kwargs:
    residual_base: {kp: 2500.0, kd_approach: 100.0, approach_threshold: 0.05}
    residual_scale: [0.025, 0.025, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1.0, 0, 1.0, 0]
    reward_weights: {impact: 4.0, force: 4.0, approach_time: 2.0, path: 20.0}
    force_servo_gain: 20.0
