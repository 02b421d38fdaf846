-- wrk script: POST /query with one repeated instruction (docs/API.md, Load).
wrk.method = "POST"
wrk.body = '{"instruction": "I\'m feeling hungry"}'
wrk.headers["Content-Type"] = "application/json"
