"""PyBullet simulator of a StarlETH-like quadruped on generated rough terrain."""
