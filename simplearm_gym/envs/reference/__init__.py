"""The Reference suite: which object the history singled out (highlighted, handled in the video,
placed before or after a press, or k-th in a sequence)."""
