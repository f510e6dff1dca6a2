"""Robot supervisor node: places, commands and resets runs, calls the recorder."""
