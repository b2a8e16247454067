use teachbots_web::protocol::{Button, ClientMsg, Role, ServerMsg, code, needs_control, parse};

fn err_code(text: &str) -> String {
    match parse(text) {
        Err(ServerMsg::Error { code, .. }) => code,
        other => panic!("{text:?} parsed as {other:?}"),
    }
}

#[test]
fn every_message_parses_from_its_documented_json() {
    let cases = [
        (
            r#"{"type":"hello","role":"control"}"#,
            ClientMsg::Hello {
                role: Role::Control,
            },
        ),
        (
            r#"{"type":"hello","role":"watch"}"#,
            ClientMsg::Hello { role: Role::Watch },
        ),
        (
            r#"{"type":"press","action":"forward"}"#,
            ClientMsg::Press {
                action: Some(Button::Forward),
            },
        ),
        (
            r#"{"type":"press","action":null}"#,
            ClientMsg::Press { action: None },
        ),
        (
            r#"{"type":"mode","learn":false}"#,
            ClientMsg::Mode { learn: false },
        ),
        (
            r#"{"type":"speed","value":0.25}"#,
            ClientMsg::Speed { value: 0.25 },
        ),
        (
            r#"{"type":"pause","paused":true}"#,
            ClientMsg::Pause { paused: true },
        ),
        (r#"{"type":"reset"}"#, ClientMsg::Reset),
        (r#"{"type":"save"}"#, ClientMsg::Save),
        (r#"{"type":"ping","t":12.5}"#, ClientMsg::Ping { t: 12.5 }),
    ];
    for (text, want) in cases {
        assert_eq!(parse(text).unwrap(), want, "{text}");
        // and back: what we document is what we emit
        let again = serde_json::to_string(&want).unwrap();
        assert_eq!(parse(&again).unwrap(), want);
    }
}

#[test]
fn button_names_are_the_tables_action_names_in_column_order() {
    use teachbots_brain::FollowAction;
    for (b, name) in [
        (Button::Right, "right"),
        (Button::Left, "left"),
        (Button::Forward, "forward"),
        (Button::Stop, "stop"),
    ] {
        let a: FollowAction = b.into();
        assert_eq!(a.name(), name);
        assert_eq!(teachbots_tables::FOLLOW_ACTIONS[a.index()], name);
    }
}

#[test]
fn malformed_messages_get_an_error_reply_with_a_code() {
    for bad in [
        "",
        "not json",
        "[]",
        "null",
        r#"{"type":"fly"}"#,
        r#"{"role":"control"}"#,
        r#"{"type":"press","action":"jump"}"#,
        r#"{"type":"press"}"#,
        r#"{"type":"press","action":"left","extra":1}"#,
        r#"{"type":"mode","learn":"yes"}"#,
        r#"{"type":"speed","value":"fast"}"#,
        "\u{0}\u{ffff}",
    ] {
        assert_eq!(err_code(bad), code::MALFORMED, "{bad:?}");
    }
    assert_eq!(err_code(&"x".repeat(5000)), code::MALFORMED);
    for s in ["0.1", "4.5", "-1", "0", "1e300"] {
        assert_eq!(
            err_code(&format!(r#"{{"type":"speed","value":{s}}}"#)),
            code::RANGE
        );
    }
    // A huge speed is shown short in the reply, not as its 301 digits.
    match parse(r#"{"type":"speed","value":1e300}"#) {
        Err(ServerMsg::Error { message, .. }) => {
            assert!(message.contains("1e300") && message.len() < 80, "{message}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn only_hello_and_ping_are_open_to_watchers() {
    assert!(!needs_control(&ClientMsg::Hello {
        role: Role::Control
    }));
    assert!(!needs_control(&ClientMsg::Ping { t: 0.0 }));
    assert!(needs_control(&ClientMsg::Press { action: None }));
    assert!(needs_control(&ClientMsg::Reset));
    assert!(needs_control(&ClientMsg::Save));
}

#[test]
fn replies_serialise_with_their_type_tag() {
    let e = ServerMsg::error(code::CONTROLLER_BUSY, "x").to_json();
    let v: serde_json::Value = serde_json::from_str(&e).unwrap();
    assert_eq!(v["type"], "error");
    assert_eq!(v["code"], "controller-busy");
    let p: serde_json::Value = serde_json::from_str(&ServerMsg::Pong { t: 3.0 }.to_json()).unwrap();
    assert_eq!(p["type"], "pong");
    assert_eq!(p["t"], 3.0);
}
