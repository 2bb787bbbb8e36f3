"""People in the simulated kitchen: what they do (:mod:`~sim.people.acts`), the scenario files'
vocabulary and checks (:mod:`~sim.people.scenario`), a scenario acted out (:mod:`~sim.people.driver`)."""
