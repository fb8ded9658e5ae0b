"""The haptic world: objects, hands, their rules, and the worlds a learner explores."""
