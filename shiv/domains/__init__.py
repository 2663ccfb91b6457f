"""Task domains: Gymnasium environments with a supervisor, a demonstrator and a cost."""
