-- wrk script: POST /query with a new instruction every time, over the words of 8 everyday
-- instructions (the digits are no words: docs/API.md, Load).
local pool = {"I need to use the toilet", "time to sleep", "I'm feeling hungry", "where can I wash my clothes",
              "I want to watch a movie", "where is my desk", "I need a shower", "where do we eat our meals"}
local counter = 0
local id = 0
function setup(thread)
  thread:set("id", id)
  id = id + 1
end
function request()
  counter = counter + 1
  local body = string.format('{"instruction": "where is room %d-%d for %s"}', id, counter, pool[counter % #pool + 1])
  return wrk.format("POST", "/query", {["Content-Type"] = "application/json"}, body)
end
