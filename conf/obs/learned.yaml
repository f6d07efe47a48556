# The frozen encoder of an srl-train run folder (run=...) applied to the rendered frame.
name: learned
policy: MlpPolicy
