"""The experiment harness: arms x seeds of committees trained by rl/, evaluated the same way, reported with
the seed as the unit. spec.py (what to run), trial.py (one arm at one seed), runner.py (the trials on Ray),
report.py (results.json, results.md, plots), baseline.py (one experiment against another). It sits on top
of pacman_ros/rl/, which is the learner only and never imports this package."""
