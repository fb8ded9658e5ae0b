"""The learner: Merge SOM, next-action generator, exploration loop and metrics."""
