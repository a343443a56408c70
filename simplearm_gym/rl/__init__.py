"""RL baselines at the subgoal level (stable-baselines3): discrete subgoal choices, training, reports."""
