# expect: scene
# message: mapping
# nothing here
