"""Helpers shared by test folders: paths, synthetic scenes, the test StageContext, a sample run."""
