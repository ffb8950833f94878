"""Signals: the paper's RC circuit, the scope model, test signals, loaders, event-triggered sampling."""
