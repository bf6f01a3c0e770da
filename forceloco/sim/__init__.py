"""Physics backends behind one interface (`backend.PhysicsBackend`)."""
