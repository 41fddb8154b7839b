"""Crowdsourcing toolkit: MTurk HIT export, results import, worker filters, aggregation (majority,
Dawid-Skene, one-coin), agreement, consensus gestures and the TED Gesture-Type pickle."""
